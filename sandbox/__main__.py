"""``python -m sandbox`` is the ``reactive-sandbox`` command line."""

import sys

from sandbox.cli.main import main

sys.exit(main())
