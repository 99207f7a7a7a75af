"""The time-varying continuous controller with a virtual goal (Ch. 3, §3.2).

- :mod:`~sandbox.core.controllers.time_varying.controller`: The time-varying continuous controller with a virtual goal (Ch. 3, §3.2).
- :mod:`~sandbox.core.controllers.time_varying.geometry`: Obstacle preparation for the Ch. 3 time-varying controller.
- :mod:`~sandbox.core.controllers.time_varying.law`: The virtual goal's law (3.2.13) and its switching memory, for a batch.
- :mod:`~sandbox.core.controllers.time_varying.params`: Gains of the Ch. 3 time-varying controller (:mod:`sandbox.core.controllers.time_varying.controller`).
"""
