"""Files for elsewhere: SVG thumbnails, and IR-SIM's YAML out and back in."""
