"""Robot models: parameters, start states and the dynamics, behind one registry.

State vectors are batched ``(N, nx)``:

- ``double_integrator`` (2-D/3-D): ``[q, v]``; ``q̇ = v``, ``v̇ = u`` with
  ``‖u‖ ≤ ā`` and ``‖v‖ ≤ v̄`` (Assumption 2).
- ``unicycle`` (kinematic): ``[x, y, θ, v]``; ``ẋ = v cos θ``, ``ẏ = v sin θ``,
  ``θ̇ = ω``, ``|v| ≤ v̄``, ``|ω| ≤ ω̄`` (Ch. 5).
- ``dynamic_unicycle``: ``[x, y, θ, V]``; ``V̇ = F/M`` (4.4.1), driven by an
  acceleration through the compensator (4.4.2) with the guard ``V ≥ δ``, and
  optional wheels (``wheel_radius``, ``axle_length``, ``max_wheel_speed``, §4.4.2).
- ``differential_drive``: a kinematic unicycle whose ``(v, ω)`` is realised by
  wheel speeds (5.3.25) saturated at ``max_wheel_speed``.

Every model enforces its own limits at every step; :attr:`ModelSpec.usage`
measures what a step used of them (:mod:`sandbox.core.robots.limits`).  The
compensator saturates in this order: ``u`` to ``‖u‖ ≤ ā``; then ``u`` is scaled as
a whole (its direction kept) until the turn rate ``ω = u⊥/V`` meets ``ω̄`` and the
turn rate the wheels allow at the current speed, ``2(rΩ − V)/L``; the speed change
is bounded so that ``δ ≤ V ≤ min(v̄, rΩ)``; a last clip of ``ω`` accounts for the
speed gained during the step.  The kinematic models with ``max_accel`` bound
``|Δv| ≤ ā·dt``; the differential drive then clips ``ω`` to its wheels.

Integration holds the command constant over a step (zero-order hold).  The double
integrator is integrated exactly (``q += v·dt + ½u·dt²``) and then projected onto
the speed bound; the unicycles use RK4.

An acceleration command drives a unicycle or differential drive through
:func:`heading_adapter`: by default it realises the double integrator's next
velocity; ``accel_adapter: "heading"`` is the thesis's (2.5.2),
``v = min(v̄, ‖u‖)``, desired heading ``atan2(u_y, u_x)``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from sandbox.core.compiled import numba_enabled
from sandbox.core.robots import models_compiled
from sandbox.core.robots.limits import LIMIT_NAMES, StepUsage, point_usage, usage, wheel_speeds
from sandbox.core.rows import clip_norm
from sandbox.core.types import Array, Command, CommandKind, RobotState
from sandbox.core.world import Limits

__all__ = [
    "MODELS",
    "DifferentialDriveParams",
    "DoubleIntegratorParams",
    "DynamicUnicycleParams",
    "ModelParams",
    "ModelSpec",
    "PoseStart",
    "UnicycleParams",
    "VelocityStart",
    "get_model",
    "wrap_angle",
]

_FROZEN = ConfigDict(frozen=True, extra="forbid")

PositiveOrNone = Annotated[float | None, Field(gt=0)]


class ModelParams(BaseModel):
    """What every robot model has: a radius, a sensor range and its limits."""

    model_config = _FROZEN
    radius: float = Field(0.5, ge=0, description="Robot radius R (m); 0 is a point robot.")
    sensor_range: float = Field(
        2.0, gt=0, description="Sensor range Rs (m), measured from the robot's centre."
    )

    @property
    def limits(self) -> Limits:
        """The bounds a controller may plan with (``None``: unbounded)."""
        return Limits()


class _Steered(ModelParams):
    """A unicycle-type model: bounded speed, acceleration and turn rate."""

    max_speed: float
    max_turn_rate: float | None
    max_accel: float | None

    @property
    def limits(self) -> Limits:
        return Limits(self.max_speed, self.max_accel, self.max_turn_rate)


class DoubleIntegratorParams(ModelParams):
    """``q̇ = v``, ``v̇ = u`` (2.3.1) in 2-D or 3-D."""

    max_speed: PositiveOrNone = Field(2.0, description="Speed bound v̄r (m/s); null: none.")
    max_accel: PositiveOrNone = Field(None, description="Acceleration bound ār (m/s²).")

    @property
    def limits(self) -> Limits:
        return Limits(self.max_speed, self.max_accel)


class UnicycleParams(_Steered):
    """Kinematic unicycle of Ch. 5 (5.2.1)."""

    max_speed: float = Field(2.0, gt=0, description="Forward speed bound v̄r (m/s).")
    max_turn_rate: float = Field(6.0, gt=0, description="Turn-rate bound ω̄r (rad/s).")
    max_accel: PositiveOrNone = Field(
        None, description="Bound on the forward acceleration |dv/dt| (m/s²); null: none."
    )
    accel_adapter: Literal["integrate", "heading"] = Field(
        "integrate",
        description=(
            "How an acceleration command u drives this robot. 'integrate': the velocity "
            "v + u·dt of a double integrator is realised (heading atan2, speed its norm); "
            "'heading': the thesis's (2.5.2), v = min(V̄, ‖u‖), heading atan2(u)."
        ),
    )


class DynamicUnicycleParams(_Steered):
    """Dynamic unicycle (4.4.1) with the compensator (4.4.2)."""

    max_speed: float = Field(2.0, gt=0, description="Forward speed bound (m/s).")
    max_turn_rate: PositiveOrNone = Field(None, description="Turn-rate bound (rad/s).")
    max_accel: PositiveOrNone = Field(None, description="Bound on the input acceleration.")
    mass: float = Field(1.0, gt=0, description="Mass M (kg).")
    min_speed: float = Field(
        0.1, gt=0, description="δ: the compensator is singular at V = 0, keep V ≥ δ (m/s)."
    )
    wheel_radius: PositiveOrNone = Field(None, description="Wheel radius r (m); null: no wheels.")
    axle_length: PositiveOrNone = Field(None, description="Axle length L (m); null: no wheels.")
    max_wheel_speed: PositiveOrNone = Field(
        None, description="Wheel speed bound Ω (rad/s): (V ± Lω/2)/r ≤ Ω; null: no wheels."
    )

    @property
    def wheels(self) -> tuple[float, float, float] | None:
        """``(r, L, Ω)`` when all three are given."""
        r, d, big = self.wheel_radius, self.axle_length, self.max_wheel_speed
        return None if r is None or d is None or big is None else (r, d, big)


class DifferentialDriveParams(UnicycleParams):
    """Differential drive (5.3.25): ``v = r(ωR + ωL)/2``, ``ω = r(ωR − ωL)/d``."""

    wheel_radius: float = Field(0.6, gt=0, description="Wheel radius r (m).")
    axle_length: float = Field(1.821, gt=0, description="Axle length d (m).")
    max_wheel_speed: float = Field(50 / 3, gt=0, description="Wheel speed bound Ω (rad/s).")


class VelocityStart(BaseModel):
    """Start of a double integrator."""

    model_config = _FROZEN
    position: tuple[float, ...] = Field(description="Start position (m).")
    velocity: tuple[float, ...] | None = Field(None, description="Start velocity (m/s); rest.")


class PoseStart(BaseModel):
    """Start of a unicycle-type model."""

    model_config = _FROZEN
    position: tuple[float, float] = Field(description="Start position (m).")
    heading: float = Field(0.0, description="Heading θ (rad, from +x).")
    speed: float = Field(0.0, description="Forward speed (m/s).")


def wrap_angle(a: Array) -> Array:
    """``Φ(α)``: wrap to ``(−π, π]`` (5.3.2)."""
    return np.pi - np.mod(np.pi - a, 2.0 * np.pi)


def _di_step(p: ModelParams, x: Array, cmd: Command, dt: float) -> tuple[Array, Array]:
    assert isinstance(p, DoubleIntegratorParams)
    if numba_enabled():
        b = models_compiled.bound
        return models_compiled.di_step(x, cmd.value, dt, b(p.max_accel), b(p.max_speed))  # type: ignore[no-any-return]
    dim = x.shape[1] // 2
    q, v = x[:, :dim], x[:, dim:]
    u = clip_norm(cmd.value, p.max_accel)
    v_new = clip_norm(v + u * dt, p.max_speed)
    q_new = q + 0.5 * (v + v_new) * dt
    return np.concatenate([q_new, v_new], axis=1), u


def _unicycle_rates(x: Array, v: Array, w: Array, a: Array) -> Array:
    th = x[:, 2]
    return np.stack([x[:, 3] * np.cos(th), x[:, 3] * np.sin(th), w, a], axis=1)


def _rk4(x: Array, v: Array, w: Array, a: Array, dt: float) -> Array:
    k1 = _unicycle_rates(x, v, w, a)
    k2 = _unicycle_rates(x + 0.5 * dt * k1, v, w, a)
    k3 = _unicycle_rates(x + 0.5 * dt * k2, v, w, a)
    k4 = _unicycle_rates(x + dt * k3, v, w, a)
    return x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


def heading_adapter(
    x: Array,
    u: Array,
    max_speed: float,
    max_turn_rate: float | None,
    dt: float,
    mode: str = "heading",
) -> Array:
    """Acceleration ``u`` → twist ``(v, ω)`` for a unicycle state ``x = [x, y, θ, v]``.

    ``mode == "heading"`` is (2.5.2): ``v = min(v̄, ‖u‖)``, turn towards ``atan2(u)``.
    ``mode == "integrate"`` realises the double integrator's next velocity
    ``w = v·(cos θ, sin θ) + u·dt``: ``v = min(v̄, ‖w‖)``, turn towards ``atan2(w)``.
    Either way the robot turns at up to ``ω̄`` and its speed is scaled by
    ``max(0, cos(heading error))``, so it turns on the spot before it drives off.
    """
    th = x[:, 2]
    if mode == "integrate":
        u = x[:, 3:4] * np.stack([np.cos(th), np.sin(th)], axis=1) + u * dt
    mag = np.linalg.norm(u, axis=1)
    desired = np.where(mag > 1e-12, np.arctan2(u[:, 1], u[:, 0]), th)
    err = wrap_angle(desired - th)
    w = err / dt
    if max_turn_rate is not None:
        w = np.clip(w, -max_turn_rate, max_turn_rate)
    residual = err - w * dt
    speed = np.minimum(max_speed, mag) * np.maximum(0.0, np.cos(residual))
    return np.stack([speed, w], axis=1)


def _twist(p: UnicycleParams, x: Array, cmd: Command, dt: float) -> Array:
    if cmd.kind == "accel":
        return heading_adapter(x, cmd.value, p.max_speed, p.max_turn_rate, dt, p.accel_adapter)
    return cmd.value


def _unicycle_step(p: ModelParams, x: Array, cmd: Command, dt: float) -> tuple[Array, Array]:
    assert isinstance(p, UnicycleParams)
    tw = _twist(p, x, cmd, dt)
    v = np.clip(tw[:, 0], -p.max_speed, p.max_speed)
    w = np.clip(tw[:, 1], -p.max_turn_rate, p.max_turn_rate)
    if isinstance(p, DifferentialDriveParams):
        r, d, big = p.wheel_radius, p.axle_length, p.max_wheel_speed
        wr, wl = (2 * v + d * w) / (2 * r), (2 * v - d * w) / (2 * r)
        scale = np.minimum(1.0, big / np.maximum(np.maximum(abs(wr), abs(wl)), 1e-300))
        v, w = v * scale, w * scale
    if p.max_accel is not None:
        step = p.max_accel * dt
        v = np.clip(v, x[:, 3] - step, x[:, 3] + step)
        if isinstance(p, DifferentialDriveParams):
            r, d, big = p.wheel_radius, p.axle_length, p.max_wheel_speed
            v = np.clip(v, -r * big, r * big)
            room = 2.0 * (r * big - np.abs(v)) / d
            w = np.clip(w, -room, room)
    accel = (v - x[:, 3]) / dt
    x0 = x.copy()
    x0[:, 3] = v
    out = _rk4(x0, v, w, np.zeros_like(v), dt)
    out[:, 2] = wrap_angle(out[:, 2])
    heading = np.stack([np.cos(x[:, 2]), np.sin(x[:, 2])], axis=1)
    return out, heading * accel[:, None]


def _dyn_step(p: ModelParams, x: Array, cmd: Command, dt: float) -> tuple[Array, Array]:
    """(4.4.1) under the compensator (4.4.2), saturated as the module doc says."""
    assert isinstance(p, DynamicUnicycleParams)
    u = clip_norm(cmd.value, p.max_accel)
    th, V = x[:, 2], np.maximum(x[:, 3], p.min_speed)
    c, s = np.cos(th), np.sin(th)
    w = (u[:, 1] * c - u[:, 0] * s) / V  # (4.4.2)
    a = u[:, 0] * c + u[:, 1] * s  # F/M
    wheels = p.wheels
    v_cap = p.max_speed if wheels is None else min(p.max_speed, wheels[0] * wheels[2])
    w_cap = np.full(V.shape, np.inf if p.max_turn_rate is None else p.max_turn_rate)
    if wheels is not None:
        r, d, big = wheels
        w_cap = np.minimum(w_cap, 2.0 * np.maximum(r * big - V, 0.0) / d)
    scale = np.minimum(1.0, w_cap / np.maximum(np.abs(w), 1e-300))
    w, a = w * scale, a * scale
    a = np.clip(a, (p.min_speed - V) / dt, (v_cap - V) / dt)
    if wheels is not None:
        room = 2.0 * np.maximum(r * big - np.maximum(V, V + a * dt), 0.0) / d
        w = np.clip(w, -room, room)
    x0 = x.copy()
    x0[:, 3] = V
    out = _rk4(x0, V, w, a, dt)
    out[:, 3] = np.clip(out[:, 3], p.min_speed, v_cap)
    out[:, 2] = wrap_angle(out[:, 2])
    applied = np.stack([a * c - V * w * s, a * s + V * w * c], axis=1)
    return out, applied


def _turn_rate(x: Array, x_next: Array, dt: float) -> Array:
    out: Array = np.abs(wrap_angle(x_next[:, 2] - x[:, 2])) / dt
    return out


def _di_usage(p: ModelParams, x: Array, x_next: Array, applied: Array, dt: float) -> StepUsage:
    assert isinstance(p, DoubleIntegratorParams)
    if numba_enabled():
        b = models_compiled.bound
        turn, wheel, flags = models_compiled.point_flags(
            x_next, applied, b(p.max_speed), b(p.max_accel), len(LIMIT_NAMES)
        )
        return StepUsage(turn, wheel, flags)
    dim = x.shape[1] // 2
    return point_usage(x_next[:, dim:], applied, (p.max_speed, p.max_accel))


def _steered_usage(p: ModelParams, x: Array, x_next: Array, applied: Array, dt: float) -> StepUsage:
    assert isinstance(p, _Steered)
    w = _turn_rate(x, x_next, dt)
    speed = np.maximum(np.abs(x[:, 3]), np.abs(x_next[:, 3]))
    if isinstance(p, DynamicUnicycleParams):
        wheels = p.wheels
        accel = np.linalg.norm(applied, axis=1)
    else:
        wheels = None
        if isinstance(p, DifferentialDriveParams):
            wheels = (p.wheel_radius, p.axle_length, p.max_wheel_speed)
        speed = np.abs(x_next[:, 3])
        accel = np.abs(x_next[:, 3] - x[:, 3]) / dt
    wheel = np.full(w.shape, np.nan) if wheels is None else wheel_speeds(speed, w, *wheels[:2])
    big = None if wheels is None else wheels[2]
    return usage(speed, accel, w, wheel, (p.max_speed, p.max_accel, p.max_turn_rate, big))


def _di_observe(p: ModelParams, x: Array) -> RobotState:
    dim = x.shape[1] // 2
    return RobotState(x[:, :dim], x[:, dim:])


def _uni_observe(p: ModelParams, x: Array) -> RobotState:
    th = x[:, 2]
    vel = x[:, 3:4] * np.stack([np.cos(th), np.sin(th)], axis=1)
    return RobotState(x[:, :2], vel, th)


def _di_init(p: ModelParams, start: BaseModel, dim: int) -> Array:
    assert isinstance(start, VelocityStart)
    v = start.velocity if start.velocity is not None else (0.0,) * dim
    return np.array([*start.position, *v], dtype=float)


def _uni_init(p: ModelParams, start: BaseModel, dim: int) -> Array:
    assert isinstance(start, PoseStart)
    return np.array([*start.position, start.heading, start.speed], dtype=float)


def _dyn_init(p: ModelParams, start: BaseModel, dim: int) -> Array:
    assert isinstance(p, DynamicUnicycleParams) and isinstance(start, PoseStart)
    x = _uni_init(p, start, dim)
    x[3] = max(x[3], p.min_speed)
    return x


@dataclass(frozen=True)
class ModelSpec:
    """A registered robot model.

    Attributes:
        kind: the scenario's ``model.kind``.
        params: frozen pydantic model of the model's parameters.
        start: pydantic model of ``robots[i].start``.
        dims: supported dimensions.
        accepts: command kinds it can execute (acceleration through an adapter).
        initial_state: ``(params, start, dim) -> (nx,)``.
        observe: ``(params, x (N, nx)) -> RobotState``.
        step: ``(params, x, command, dt) -> (x_next, applied_accel (N, dim))``.
        usage: ``(params, x, x_next, applied, dt) -> StepUsage``: what the step used
            of the model's limits.
    """

    kind: str
    title: str
    params: type[ModelParams]
    start: type[BaseModel]
    dims: frozenset[int]
    accepts: frozenset[CommandKind]
    initial_state: Callable[[ModelParams, BaseModel, int], Array]
    observe: Callable[[ModelParams, Array], RobotState]
    step: Callable[[ModelParams, Array, Command, float], tuple[Array, Array]]
    usage: Callable[[ModelParams, Array, Array, Array, float], StepUsage]


_BOTH: frozenset[CommandKind] = frozenset({"accel", "twist"})
_ACCEL: frozenset[CommandKind] = frozenset({"accel"})

MODELS: Mapping[str, ModelSpec] = {
    spec.kind: spec
    for spec in (
        ModelSpec(
            "double_integrator",
            "Double integrator (point mass)",
            DoubleIntegratorParams,
            VelocityStart,
            frozenset({2, 3}),
            _ACCEL,
            _di_init,
            _di_observe,
            _di_step,
            _di_usage,
        ),
        ModelSpec(
            "unicycle",
            "Kinematic unicycle",
            UnicycleParams,
            PoseStart,
            frozenset({2}),
            _BOTH,
            _uni_init,
            _uni_observe,
            _unicycle_step,
            _steered_usage,
        ),
        ModelSpec(
            "dynamic_unicycle",
            "Dynamic unicycle with compensator",
            DynamicUnicycleParams,
            PoseStart,
            frozenset({2}),
            _ACCEL,
            _dyn_init,
            _uni_observe,
            _dyn_step,
            _steered_usage,
        ),
        ModelSpec(
            "differential_drive",
            "Differential drive",
            DifferentialDriveParams,
            PoseStart,
            frozenset({2}),
            _BOTH,
            _uni_init,
            _uni_observe,
            _unicycle_step,
            _steered_usage,
        ),
    )
}


def get_model(kind: str) -> ModelSpec:
    """The registered model ``kind``; ``KeyError`` lists the known ones."""
    try:
        return MODELS[kind]
    except KeyError:
        raise KeyError(f"unknown robot model {kind!r}; known: {', '.join(MODELS)}") from None
