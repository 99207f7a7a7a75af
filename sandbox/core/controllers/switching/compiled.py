"""The compiled step of the switching controller (Ch. 2, §2.3), used with numba.

The same law as :func:`sandbox.core.controllers.switching.controller.step`, whose numpy code
stays the reference (the tests compare both paths to the last bit): the per-robot
arithmetic of (2.1.6), Definition 7, (2.3.2)–(2.3.5) and (2.3.7) runs in four
kernels instead of ≈ 150 small numpy calls, and the level-set projection goes
through :func:`~sandbox.core.controllers.switching.plan.project_to_level`'s
compiled path.  Each kernel performs the numpy code's floating-point operations in
the same order.

1. :func:`law_a`: ``Pa``, ``Pr``, the standard command, ``V`` and *trapped*.
2. :func:`advance_targets`: where (2.3.3) moves each stage-B planned goal over ``dt``.
3. :func:`advance_finish`: after the projection, (2.3.5) and the closed-curve stop.
4. :func:`transitions`: B → A and A → B, the command (2.3.2) and the telemetry.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from sandbox.core.compiled import kernel
from sandbox.core.constants import DIVISION_FLOOR, TINY
from sandbox.core.controllers.switching.memory import (
    STAGE_B_SCALARS,
    SwitchingMemory,
    memory_arrays,
    stage_a,
    step_telemetry,
)
from sandbox.core.controllers.switching.params import SwitchingParams
from sandbox.core.controllers.switching.plan import escape_tangent, project_to_level
from sandbox.core.fields.barrier_compiled import log_barrier_sum
from sandbox.core.types import Array, BoolArray, Command, RobotState, Telemetry
from sandbox.core.world import WorldView

__all__ = ["advance_finish", "advance_targets", "law_a", "step", "transitions"]

_TINY = TINY
_FLOOR = DIVISION_FLOOR


@kernel
def _sq(x, i):  # type: ignore[no-untyped-def]
    """``Σk x[i, k]²`` in numpy's row order."""
    s = x[i, 0] * x[i, 0]
    for k in range(1, x.shape[1]):
        s += x[i, k] * x[i, k]
    return s


def law_a(
    q: Array,
    v: Array,
    goal: Array,
    cval: Array,
    pr: Array,
    gr: Array,
    k1: float,
    D: float,
    xi: float,
    sigma: float,
    vel_cmd: bool,
    stage: npt.NDArray[np.int64],
) -> tuple[Array, Array, Array, Array, Array, Array, Array, BoolArray]:
    """(2.1.3), (2.1.6), ``V`` of Lemma 2.3.3 and Definition 7, per robot.

    ``pr``/``gr``: ``Pr`` (2.1.5) and ``∇Pr`` at the robots; ``cval`` their clearances.
    Returns ``Pa``, ``∇Pa``, ``Pr``, ``∇Pr``, the standard command, its velocity
    form, ``V`` and *trapped*.
    """
    n, dim = q.shape
    pa, ga, u_std, u_v = np.empty(n), np.empty((n, dim)), np.empty((n, dim)), np.empty((n, dim))
    V, trapped = np.empty(n), np.zeros(n, dtype=bool)
    _law_a(
        q, v, goal, cval, pr, gr, k1, D, xi, sigma, vel_cmd, stage, pa, ga, u_std, u_v, V, trapped
    )
    return pa, ga, pr, gr, u_std, u_v, V, trapped


@kernel
def _law_a(
    q, v, goal, cval, pr, gr, k1, D, xi, sigma, vel_cmd, stage, pa, ga, u_std, u_v, V, trapped
):  # type: ignore[no-untyped-def]
    n, dim = q.shape
    m = cval.shape[1]
    dk = 2.0 * k1
    for i in range(n):
        s = 0.0
        for k in range(dim):
            e = q[i, k] - goal[i, k]
            s = s + e * e if k else e * e
            ga[i, k] = dk * e
        pa[i] = k1 * s
        dmin = np.inf
        if m:
            dmin = cval[i, 0]
            for j in range(1, m):
                dmin = min(dmin, cval[i, j])
        for k in range(dim):
            f = -(ga[i, k] + gr[i, k])
            u_std[i, k] = f - xi * v[i, k]
            u_v[i, k] = f / (1.0 + xi) if vel_cmd else u_std[i, k]
        vv = _sq(v, i)
        V[i] = (pa[i] + pr[i]) + 0.5 * vv
        trapped[i] = (
            stage[i] != 1
            and dmin > 0.0
            and dmin < D
            and math.sqrt(vv) <= sigma
            and math.sqrt(_sq(u_v, i)) <= sigma
        )


@kernel
def advance_targets(q, v, qp, grad, tangent, stopped, closed, rows, c, dt, sign, planar, gk):  # type: ignore[no-untyped-def]
    """The stage-B rows whose ``qp`` moves, their start and (2.3.3)'s target.

    ``c = δ²·min(ξ − γ, kaγ)`` and ``gk = γ(1 + ξ) + ka``; ``n⊥`` as
    :func:`~sandbox.core.controllers.switching.plan.perp_direction`.
    """
    dim = q.shape[1]
    k = rows.shape[0]
    move = np.zeros(k, dtype=np.bool_)
    step = np.zeros((k, dim))
    nperp = np.zeros(dim)
    rot = np.zeros(dim)
    for a in range(k):
        r = rows[a]
        if stopped[r] or closed[r]:
            continue
        se = 0.0
        for d in range(dim):
            e = q[r, d] - qp[r, d]
            se = se + e * e if d else e * e
        speed = c / (gk * ((math.sqrt(_sq(v, r)) + math.sqrt(se)) + 1.0))
        if planar:
            g, t = grad[r], tangent[r]
            rot[0] = g[1] * t[2] - g[2] * t[1]
            rot[1] = g[2] * t[0] - g[0] * t[2]
            rot[2] = g[0] * t[1] - g[1] * t[0]
        else:
            rot[0] = sign * grad[r, 1]
            rot[1] = sign * -grad[r, 0]
        nr = rot[0] * rot[0]
        for d in range(1, dim):
            nr += rot[d] * rot[d]
        nr = math.sqrt(nr)
        if not (nr > _TINY and dt > 0.0):
            continue
        move[a] = True
        for d in range(dim):
            nperp[d] = rot[d] / nr
            step[a, d] = (speed * dt) * nperp[d]
    sub = rows[move]
    start = np.empty((sub.shape[0], dim))
    target = np.empty((sub.shape[0], dim))
    b = 0
    for a in range(k):
        if move[a]:
            for d in range(dim):
                start[b, d] = qp[rows[a], d]
                target[b, d] = qp[rows[a], d] + step[a, d]
            b += 1
    return sub, start, target


@kernel
def advance_finish(
    sub,
    start,
    proj,
    gnew,
    err,
    qp,
    grad,
    level_error,
    travelled,
    stopped,
    closed,
    pa_ab,
    switch_point,
    goal,
    k1,
    sigma,
    eps,
):  # type: ignore[no-untyped-def]
    """Store the projected ``qp``; (2.3.5) and the closed level curve (module doc)."""
    dim = qp.shape[1]
    for a in range(sub.shape[0]):
        r = sub[a]
        if not math.isfinite(err[a]):  # landed in an obstacle: keep the previous point
            for d in range(dim):
                proj[a, d] = start[a, d]
            err[a] = level_error[r]
        if math.sqrt(_sq(gnew, a)) > _TINY:
            for d in range(dim):
                grad[r, d] = gnew[a, d]
        moved = 0.0
        pa = 0.0
        back = 0.0
        for d in range(dim):
            qp[r, d] = proj[a, d]
            x = proj[a, d] - start[a, d]
            y = proj[a, d] - goal[r, d]
            z = proj[a, d] - switch_point[r, d]
            moved = moved + x * x if d else x * x
            pa = pa + y * y if d else y * y
            back = back + z * z if d else z * z
        level_error[r] = err[a]
        travelled[r] += math.sqrt(moved)
        stopped[r] = stopped[r] or pa_ab[r] - k1 * pa >= sigma
        shut = travelled[r] > 4.0 * eps and math.sqrt(back) < 0.5 * eps
        closed[r] = closed[r] or (shut and not stopped[r])


@kernel
def transitions(
    q,
    v,
    goal,
    t,
    pa,
    ga,
    pr,
    gr,
    u_std,
    u_v,
    V,
    trapped,
    stage,
    qp,
    level,
    v_ab,
    pa_ab,
    switch_point,
    t_switch,
    grad,
    stopped,
    closed,
    travelled,
    level_error,
    ka,
    xi,
    gamma,
    delta,
    vel_cmd,
    bound,
    u,
    to_a,
    planned,
    out,
):  # type: ignore[no-untyped-def]
    """B → A, A → B, the command (2.3.2) and the telemetry arrays; memory in place.

    ``bound`` ≤ 0 means no acceleration bound.  Fills, from the caller: ``u``
    ``(N, dim)``, ``to_a`` (False), the planned goal drawn (NaN) and ``out``
    ``(6, N)`` (NaN): ``V_AB``, ``VT`` (2.3.7), ``‖qr − qp‖``, the level error,
    ``δ`` in force and the level followed (NaN outside stage B).
    """
    n, dim = q.shape
    kx = ka + gamma * xi
    for i in range(n):
        if stage[i] == 1 and stopped[i] and v_ab[i] > V[i]:
            to_a[i] = True
            stage[i] = 0
            t_switch[i] = t
        if stage[i] == 0:
            for d in range(dim):
                qp[i, d] = goal[i, d]
        if trapped[i]:
            weak = math.sqrt(_sq(gr, i)) <= _TINY  # then −∇Pa = ∇Pr at the point (2.1.7)
            for d in range(dim):
                grad[i, d] = -ga[i, d] if weak else gr[i, d]
                qp[i, d] = q[i, d]
                switch_point[i, d] = q[i, d]
            stage[i] = 1
            level[i] = pr[i]
            v_ab[i] = V[i]
            pa_ab[i] = pa[i]
            t_switch[i] = t
            stopped[i] = False
            closed[i] = False
            travelled[i] = 0.0
            level_error[i] = 0.0
        in_b = stage[i] == 1
        ee = 0.0
        ev = 0.0
        for d in range(dim):
            e = q[i, d] - qp[i, d]
            ee = ee + e * e if d else e * e
            ev = ev + e * v[i, d] if d else e * v[i, d]
            if in_b:
                u[i, d] = -ka * e / (1.0 + xi) if vel_cmd else -ka * e - xi * v[i, d]
            else:
                u[i, d] = u_v[i, d] if vel_cmd else u_std[i, d]
        if bound > 0.0:
            scale = min(1.0, bound / max(math.sqrt(_sq(u, i)), _FLOOR))
            for d in range(dim):
                u[i, d] = u[i, d] * scale
        if in_b:
            err = math.sqrt(ee)
            for d in range(dim):
                planned[i, d] = qp[i, d]
            out[0, i] = v_ab[i]
            out[1, i] = 0.5 * ((_sq(v, i) + 2.0 * gamma * ev) + kx * (err * err))
            out[2, i] = err
            out[3, i] = level_error[i]
            out[4, i] = 0.0 if (stopped[i] or closed[i]) else delta
            out[5, i] = level[i]


def step(
    state: RobotState,
    world: WorldView,
    t: float,
    params: SwitchingParams,
    memory: SwitchingMemory,
) -> tuple[Command, SwitchingMemory, Telemetry]:
    """:func:`sandbox.core.controllers.switching.controller.step` through the kernels above.

    A batch all in stage A with none trapped takes
    :func:`~sandbox.core.controllers.switching.memory.stage_a`, as on the numpy path.
    """
    q, v = state.position, state.velocity
    n, dim = q.shape
    goal = world.goal
    dist = world.clearance(q, cutoff=params.D)
    vel_cmd = params.velocity_command
    pr, gr = log_barrier_sum(dist.value, dist.normal, 0.0, params.D, params.k2)
    pa, ga, pr, gr, u_std, u_v, V, trapped = law_a(
        q, v, goal, dist.value, pr, gr, params.k1, params.D,
        params.xi, params.sigma, vel_cmd, memory.stage,
    )  # fmt: skip
    if not (memory.stage == 1).any() and not trapped.any():
        return stage_a(memory, world, params, u_v if vel_cmd else u_std, pa, pr, V, trapped)
    m = memory_arrays(memory)
    closed_before = m["closed"].copy()
    sign = 1.0 if params.direction == "ccw" else -1.0
    rows = np.flatnonzero(m["stage"] == 1)
    if rows.size:
        c = params.delta**2 * min(params.xi - params.gamma, params.ka * params.gamma)
        gk = params.gamma * (1.0 + params.xi) + params.ka
        sub, start, target = advance_targets(
            q, v, m["qp"], m["grad"], m["tangent"], m["stopped"], m["closed"],
            rows, c, world.dt, sign, dim == 3, gk,
        )  # fmt: skip
        if sub.size:
            proj, gnew, err = project_to_level(
                world, target, m["level"][sub], m["tangent"][sub] if dim == 3 else None,
                D=params.D, k2=params.k2, max_step=0.5 * params.epsilon,
            )  # fmt: skip
            advance_finish(
                sub, start, proj, gnew, err, m["qp"], m["grad"], m["level_error"],
                m["travelled"], m["stopped"], m["closed"], m["Pa_AB"], m["switch_point"],
                goal, params.k1, params.sigma, params.epsilon,
            )  # fmt: skip
    bound = world.limits.max_accel
    u, to_a = np.empty((n, dim)), np.zeros(n, dtype=bool)
    planned, out = np.full((n, dim), np.nan), np.full((6, n), np.nan)
    transitions(
        q, v, goal, t, pa, ga, pr, gr, u_std, u_v, V, trapped, m["stage"], m["qp"],
        m["level"], m["V_AB"], m["Pa_AB"], m["switch_point"], m["t_switch"], m["grad"],
        m["stopped"], m["closed"], m["travelled"], m["level_error"], params.ka, params.xi,
        params.gamma, params.delta, vel_cmd, -1.0 if bound is None else bound,
        u, to_a, planned, out,
    )  # fmt: skip
    if dim == 3 and trapped.any():
        m["tangent"][trapped] = escape_tangent(m["grad"][trapped], sign)
    telemetry = step_telemetry(
        m["stage"], m["switch_point"], V=V, pa=pa, pr=pr, planned=planned,
        stage_b=dict(zip(STAGE_B_SCALARS, out[:5], strict=True)), level=out[5],
        trapped=trapped, switch_ab=trapped.copy(), switch_ba=to_a,
        closed=m["closed"] & ~closed_before, params=params, world=world,
    )  # fmt: skip
    return Command("accel", u), SwitchingMemory(**m), telemetry
