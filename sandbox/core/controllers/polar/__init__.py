"""The polar-coordinate unicycle controller with saturation (Ch. 5, §5.3).

- :mod:`~sandbox.core.controllers.polar.avoid`: The heading the Ch. 5 avoidance law (5.3.16) steers to: the thesis's, or along the boundary.
- :mod:`~sandbox.core.controllers.polar.controller`: The polar-coordinate unicycle controller with saturation (Ch. 5, §5.3).
"""
