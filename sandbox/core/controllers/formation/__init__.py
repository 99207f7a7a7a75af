"""Formation of networked agents with collision avoidance (Ch. 6, (6.3.5), §6.4).

- :mod:`~sandbox.core.controllers.formation.controller`: Formation of networked agents with collision avoidance (Ch. 6, (6.3.5), §6.4).
- :mod:`~sandbox.core.controllers.formation.graph`: The cooperative layer of Ch. 6: S(t), its gains and the consensus states.
- :mod:`~sandbox.core.controllers.formation.law`: The single-agent law (6.3.5) with every obstacle and every other agent (6.4.15).
- :mod:`~sandbox.core.controllers.formation.params`: Gains and team description of the Ch. 6 formation controller
"""
