"""What the command line and the browser both show: analysis reports, field grids and
their level curves, framing, and the drawing's colours."""
