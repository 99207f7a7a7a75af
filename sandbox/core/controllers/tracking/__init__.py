"""Tracking a moving target among moving obstacles (Ch. 4, (4.3.4), Fig. 4.3).

- :mod:`~sandbox.core.controllers.tracking.controller`: Tracking a moving target among moving obstacles (Ch. 4, (4.3.4), Fig. 4.3).
"""
