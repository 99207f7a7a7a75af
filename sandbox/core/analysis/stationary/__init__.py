"""Stationary points of the composite potential (Definition 4): seeds, Newton's
method, and the kink minima of overlapping repelling regions."""
