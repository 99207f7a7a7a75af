"""The switching controller's memory and its stage-A step (Ch. 2, §2.3).

Shared by the numpy step (:mod:`sandbox.core.controllers.switching.controller`, the
reference) and the compiled one (:mod:`sandbox.core.controllers.switching.compiled`):

- :class:`SwitchingMemory`, whose field list :data:`MEMORY_FIELDS` both steps copy
  and rebuild it from;
- :func:`stage_a`: the step of a batch all in stage A with none trapped, the
  standard law (2.1.6) without the stage-B bookkeeping.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import numpy.typing as npt

from sandbox.core.controllers.common import clip_norm
from sandbox.core.controllers.switching.params import SwitchingParams, delta_bound
from sandbox.core.types import Array, BoolArray, Command, RobotState, Telemetry
from sandbox.core.world import WorldView

__all__ = [
    "MEMORY_FIELDS",
    "STAGE_A",
    "STAGE_B",
    "STAGE_NAMES",
    "SwitchingMemory",
    "init",
    "memory_arrays",
    "stage_a",
    "step_telemetry",
]

STAGE_A, STAGE_B = 0, 1
#: The stages' names, in the order of their numbers.
STAGE_NAMES = ("A", "B")
#: The scalars only stage B defines (NaN in stage A), in the order they are reported.
STAGE_B_SCALARS = ("V_AB", "VT", "tracking_error", "level_error", "delta")


@dataclass(frozen=True)
class SwitchingMemory:
    """Per-robot state of the switching law (every array has the batch axis first).

    Attributes:
        stage: 0 = A, 1 = B.
        qp: planned goal (equal to the goal in stage A).
        level: ``Pr(qp(t_AB))``, the followed equipotential.
        V_AB: ``V(t_AB)``.  Pa_AB: ``Pa(qp(t_AB))``.
        switch_point: ``qp(t_AB)`` of the latest stage B (NaN before any).
        t_switch: time of the latest switch (either way; NaN before any).
        tangent: 3-D ``T`` of the current stage B, ``(N, 3)`` (zeros in 2-D).
        grad: last non-vanishing ``∇Pr(qp)``.
        stopped: (2.3.5) has set δ = 0.  closed: the level curve closed (see
            :mod:`sandbox.core.controllers.switching.controller`).
        travelled: arc length of ``qp`` in this stage B.  level_error: metres.
    """

    stage: npt.NDArray[np.int64]
    qp: Array
    level: Array
    V_AB: Array
    Pa_AB: Array
    switch_point: Array
    t_switch: Array
    tangent: Array
    grad: Array
    stopped: BoolArray
    closed: BoolArray
    travelled: Array
    level_error: Array


#: The names of :class:`SwitchingMemory`'s fields, in order.
MEMORY_FIELDS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(SwitchingMemory))


def memory_arrays(memory: SwitchingMemory) -> dict[str, Any]:
    """A copy of every field of ``memory``, by name: the step updates them in place and
    builds the next memory with ``SwitchingMemory(**arrays)``."""
    return {k: np.array(getattr(memory, k), copy=True) for k in MEMORY_FIELDS}


def init(state: RobotState, world: WorldView, params: SwitchingParams) -> SwitchingMemory:
    """Every robot in stage A, its planned goal at the goal, no switch yet."""
    n, dim = state.position.shape
    nan = np.full(n, np.nan)
    return SwitchingMemory(
        stage=np.zeros(n, dtype=np.int64),
        qp=np.array(world.goal, dtype=float, copy=True),
        level=nan.copy(),
        V_AB=nan.copy(),
        Pa_AB=nan.copy(),
        switch_point=np.full((n, dim), np.nan),
        t_switch=nan.copy(),
        tangent=np.zeros((n, 3)),
        grad=np.zeros((n, dim)),
        stopped=np.zeros(n, dtype=bool),
        closed=np.zeros(n, dtype=bool),
        travelled=np.zeros(n),
        level_error=np.zeros(n),
    )


def stage_a(
    memory: SwitchingMemory,
    world: WorldView,
    params: SwitchingParams,
    u: Array,
    pa: Array,
    pr: Array,
    V: Array,
    trapped: BoolArray,
) -> tuple[Command, SwitchingMemory, Telemetry]:
    """The step when every robot is in stage A and none is trapped: the standard law (2.1.6).

    ``u`` is the command before clipping, ``pa``/``pr``/``V`` the robots' ``Pa``
    (2.1.3), ``Pr`` (2.1.5) and ``V`` (Lemma 2.3.3).  Gives what the general step
    gives in that case, without its bookkeeping.
    """
    n = pa.shape[0]
    if not np.array_equal(memory.qp, world.goal):
        memory = replace(memory, qp=np.array(world.goal, dtype=float, copy=True))
    nan = np.full(n, np.nan)
    none = np.zeros(n, dtype=bool)
    telemetry = step_telemetry(
        memory.stage, memory.switch_point, V=V, pa=pa, pr=pr,
        planned=np.full(memory.qp.shape, np.nan), stage_b=dict.fromkeys(STAGE_B_SCALARS, nan),
        level=nan, trapped=trapped, switch_ab=none, switch_ba=none, closed=none,
        params=params, world=world,
    )  # fmt: skip
    return Command("accel", clip_norm(u, world.limits.max_accel)), memory, telemetry


def step_telemetry(
    stage: npt.NDArray[np.int64],
    switch_point: Array,
    *,
    V: Array,
    pa: Array,
    pr: Array,
    planned: Array,
    stage_b: dict[str, Array],
    level: Array,
    trapped: BoolArray,
    switch_ab: BoolArray,
    switch_ba: BoolArray,
    closed: BoolArray,
    params: SwitchingParams,
    world: WorldView,
) -> Telemetry:
    """One step's telemetry, as the numpy step, the compiled step and stage A report it.

    Args:
        stage, switch_point: the memory's, after the step (copied).
        V, pa, pr: the Lyapunov function and the potentials Pa, Pr at the robots.
        planned: the planned goal qp (NaN in stage A).
        stage_b: :data:`STAGE_B_SCALARS` (NaN in stage A).
        level: the level of Pr the planned goal follows (the ``repulsive`` contour).
        trapped, switch_ab, switch_ba, closed: the step's events.
    """
    return Telemetry(
        stage=stage.copy(),
        stage_names=STAGE_NAMES,
        lyapunov=V,
        points={"planned_goal": planned, "switch_point": switch_point.copy()},
        scalars={
            "Pa": pa,
            "Pr": pr,
            **{k: stage_b[k] for k in STAGE_B_SCALARS},
            "delta_bound": np.full(len(stage), delta_bound(params, world.limits.max_speed)),
        },
        contours={"repulsive": level},
        events={
            "trapped": trapped,
            "switch_AB": switch_ab,
            "switch_BA": switch_ba,
            "level_set_closed": closed,
        },
    )
