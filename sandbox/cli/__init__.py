"""The ``reactive-sandbox`` command line (:func:`sandbox.cli.main.main`)."""
