"""Prescribed motions of obstacles and targets: position, velocity, acceleration at t.

A motion is relative to the object's position at ``t = 0`` (``p0``), as in the
scenario format.  The ``sine`` kind is the thesis's target path (5.4.1):
``p(t) = p0 + s·û + A·sin(κ·s)·n̂`` with ``s = speed·t`` and ``n̂`` the clockwise
unit normal of ``û``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from sandbox.core.types import Array

__all__ = [
    "ConstantVelocity",
    "Kinematics",
    "Motion",
    "Samples",
    "Sine",
    "Static",
    "Waypoints",
]


@dataclass(frozen=True)
class Kinematics:
    """Position, velocity and acceleration of a moving point at one instant."""

    position: Array
    velocity: Array
    acceleration: Array


class Motion(Protocol):
    """A prescribed trajectory starting at ``p0``."""

    def at(self, t: float, p0: Array) -> Kinematics: ...

    @property
    def is_static(self) -> bool: ...


def _vec(x: object) -> Array:
    return np.asarray(x, dtype=float)


@dataclass(frozen=True)
class Static:
    """Does not move."""

    def at(self, t: float, p0: Array) -> Kinematics:
        z = np.zeros_like(p0, dtype=float)
        return Kinematics(_vec(p0), z, z.copy())

    @property
    def is_static(self) -> bool:
        return True


@dataclass(frozen=True)
class ConstantVelocity:
    """``p(t) = p0 + v·t``."""

    velocity: tuple[float, ...]

    def at(self, t: float, p0: Array) -> Kinematics:
        v = _vec(self.velocity)
        return Kinematics(_vec(p0) + v * t, v, np.zeros_like(v))

    @property
    def is_static(self) -> bool:
        return not np.any(_vec(self.velocity))


@dataclass(frozen=True)
class Waypoints:
    """Constant-speed travel along the polyline ``p0 → points[0] → points[1] …``.

    A first waypoint equal to ``p0`` is skipped.  With ``loop`` the path closes back
    to ``p0`` and repeats; without it the object stops at the last point.
    """

    points: tuple[tuple[float, ...], ...]
    speed: float
    loop: bool = False

    def _path(self, p0: Array) -> Array:
        pts = [_vec(p0)] + [_vec(p) for p in self.points]
        if len(pts) > 1 and np.allclose(pts[0], pts[1]):
            pts.pop(1)
        if self.loop and len(pts) > 1:
            pts.append(pts[0])
        return np.stack(pts)

    def at(self, t: float, p0: Array) -> Kinematics:
        path = self._path(p0)
        z = np.zeros(path.shape[1])
        if len(path) < 2 or self.speed <= 0:
            return Kinematics(path[0], z, z.copy())
        seg = np.diff(path, axis=0)
        lengths = np.linalg.norm(seg, axis=1)
        total = float(lengths.sum())
        if total == 0.0:
            return Kinematics(path[0], z, z.copy())
        s = self.speed * t
        if self.loop:
            s = s % total
        elif s >= total:
            return Kinematics(path[-1], z, z.copy())
        ends = np.cumsum(lengths)
        i = int(np.searchsorted(ends, s, side="right"))
        i = min(i, len(lengths) - 1)
        while lengths[i] == 0.0:
            i += 1
        start = ends[i] - lengths[i]
        u = seg[i] / lengths[i]
        return Kinematics(path[i] + u * (s - start), u * self.speed, z.copy())

    @property
    def is_static(self) -> bool:
        return self.speed <= 0 or not self.points


@dataclass(frozen=True)
class Sine:
    """The thesis's sinusoidal target path (5.4.1), in the plane of ``direction``."""

    direction: tuple[float, ...]
    speed: float
    amplitude: float
    wavenumber: float

    def at(self, t: float, p0: Array) -> Kinematics:
        u = _vec(self.direction)
        u = u / np.linalg.norm(u)
        n = np.zeros_like(u)
        n[0], n[1] = u[1], -u[0]  # clockwise normal in the xy-plane
        s = self.speed * t
        k, a = self.wavenumber, self.amplitude
        pos = _vec(p0) + s * u + a * np.sin(k * s) * n
        vel = self.speed * (u + a * k * np.cos(k * s) * n)
        acc = -(self.speed**2) * a * k * k * np.sin(k * s) * n
        return Kinematics(pos, vel, acc)

    @property
    def is_static(self) -> bool:
        return self.speed == 0


@dataclass(frozen=True)
class Samples:
    """Piecewise-linear interpolation of ``points`` at increasing ``times``.

    The samples are absolute positions; before the first time the object rests at
    the first sample, after the last at the last.
    """

    times: tuple[float, ...]
    points: tuple[tuple[float, ...], ...]

    def at(self, t: float, p0: Array) -> Kinematics:
        ts = _vec(self.times)
        ps = np.stack([_vec(p) for p in self.points])
        z = np.zeros(ps.shape[1])
        if t <= ts[0]:
            return Kinematics(ps[0], z, z.copy())
        if t >= ts[-1]:
            return Kinematics(ps[-1], z, z.copy())
        i = int(np.searchsorted(ts, t, side="right")) - 1
        dt = ts[i + 1] - ts[i]
        v = (ps[i + 1] - ps[i]) / dt
        return Kinematics(ps[i] + v * (t - ts[i]), v, z.copy())

    @property
    def is_static(self) -> bool:
        return len(self.points) < 2
