"""The two-stage switching controller with a planned goal (Ch. 2, §2.3).

- :mod:`~sandbox.core.controllers.switching.compiled`: The compiled step of the switching controller (Ch. 2, §2.3), used with numba.
- :mod:`~sandbox.core.controllers.switching.controller`: The two-stage switching controller with a planned goal (Ch. 2, §2.3).
- :mod:`~sandbox.core.controllers.switching.memory`: The switching controller's memory and its stage-A step (Ch. 2, §2.3).
- :mod:`~sandbox.core.controllers.switching.params`: Gains of the switching controller (Ch. 2, §2.3) and the δ bound (2.3.4).
- :mod:`~sandbox.core.controllers.switching.plan`: Geometry of the planned goal of the switching controller (Ch. 2, §2.3.1).
"""
