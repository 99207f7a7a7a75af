"""Lyapunov monitors: where a trace's ``V`` rises although a lemma says it must not.

- ``pfm`` (Lemma 2.3.3): ``V = Pa + Pr + ½‖v‖²`` has ``V̇ = −ξ‖v‖² ≤ 0`` always.
- ``switching``: ``V`` is nonincreasing within each stage A (the standard law);
  within stage B, ``VT`` of (2.3.7) has ``V̇T ≤ min(ξ − γ, kaγ)(δ² − ‖vr‖² −
  ‖qr − qp‖²)`` (2.3.9), so it may rise only while the state is within ``δ`` of
  rest: never above ``½λmax(Q)δ²`` (the *floor* of that rule).
- any other controller: its telemetry ``lyapunov`` in every stage (the Ch. 3/4
  laws state ``V̇1 ≤ 0`` too); register a :class:`MonitorRule` to refine.

A *rise* is measured from the running minimum since the start of the stretch where
the rule applies (a new stretch starts at every stage entry), so slow creeping is
caught as well as jumps, while round-off below the tolerance is not (default
``1e-6·max(1, max|V|)``).

The lemmas are continuous-time statements about C² potentials.  The engine steps
a zero-order hold, which keeps ``V`` nonincreasing to well below that tolerance on
smooth fields, but a robot that crosses a *kink* of ``P`` (the medial axis of a
sharp concave polygon corner, where the clearance is a minimum over two edges)
gains up to ``dt·‖∇P jump‖·‖v‖`` in one step: such rises are real findings about
the field (round the corners, Definition 14, with ``rf ≥ D + R``), not noise.
Telemetry rows are the values the controller computed at the start of the step
that ended at the row's ``t``.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from sandbox.core.controllers.registry import DEFAULT_MONITORS, MonitorRule
from sandbox.core.types import Array, BoolArray

__all__ = [
    "Increase",
    "MonitorRule",
    "find_increases",
    "monitor_history",
    "monitor_series",
]


@dataclass(frozen=True)
class Increase:
    """One interval where a monitored quantity rose by more than the tolerance.

    ``t_start``/``value_start``: the running minimum it rose from;
    ``t_end``/``value_end``: the peak of the rise.
    """

    quantity: str
    stage: str | None
    t_start: float
    t_end: float
    value_start: float
    value_end: float

    @property
    def rise(self) -> float:
        return self.value_end - self.value_start

    def to_json(self) -> dict[str, Any]:
        return {
            "quantity": self.quantity,
            "stage": self.stage,
            "t_start": self.t_start,
            "t_end": self.t_end,
            "value_start": self.value_start,
            "value_end": self.value_end,
            "rise": self.rise,
        }


def _runs(mask: BoolArray) -> list[tuple[int, int]]:
    """``[start, stop)`` index ranges of the True stretches of ``mask``."""
    m = np.concatenate([[False], np.asarray(mask, dtype=bool), [False]])
    edges = np.flatnonzero(np.diff(m.astype(np.int8)))
    return [(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def find_increases(
    times: Sequence[float] | Array,
    values: Sequence[float] | Array,
    *,
    required: Sequence[bool] | BoolArray | None = None,
    tol: float | None = None,
    floor: float = -np.inf,
    quantity: str = "V",
    stage: str | None = None,
    segment_starts: Sequence[bool] | BoolArray | None = None,
) -> list[Increase]:
    """Intervals where ``values`` rises by more than ``tol`` inside ``required``.

    ``floor``: rises that stay at or below this level are allowed.
    ``segment_starts``: indices where a new stretch begins even if ``required``
    stays True (a stage re-entered).  NaN values end a stretch.
    """
    t = np.asarray(times, dtype=float)
    v = np.asarray(values, dtype=float)
    req = np.ones(v.shape, dtype=bool) if required is None else np.asarray(required, dtype=bool)
    req = req & np.isfinite(v)
    if tol is None:
        finite = v[np.isfinite(v)]
        tol = 1e-6 * max(1.0, float(np.max(np.abs(finite))) if finite.size else 1.0)
    starts = (
        np.zeros(v.shape, dtype=bool)
        if segment_starts is None
        else np.asarray(segment_starts, dtype=bool)
    )
    out: list[Increase] = []
    for a, b in _runs(req):
        cuts = [a, *[int(i) for i in np.flatnonzero(starts[a + 1 : b]) + a + 1], b]
        for s0, s1 in itertools.pairwise(cuts):
            seg = v[s0:s1]
            runmin = np.minimum.accumulate(seg)
            base = np.maximum(runmin, floor)
            excess = seg - base
            bad = excess > tol
            for r0, r1 in _runs(bad):
                peak = r0 + int(np.argmax(seg[r0:r1]))
                # The running minimum this rise started from.
                k0 = int(np.flatnonzero(seg[: r0 + 1] == runmin[r0])[-1]) if r0 > 0 else 0
                out.append(
                    Increase(
                        quantity=quantity,
                        stage=stage,
                        t_start=float(t[s0 + k0]),
                        t_end=float(t[s0 + peak]),
                        value_start=float(max(seg[k0], floor)),
                        value_end=float(seg[peak]),
                    )
                )
    return out


def monitor_series(
    times: Array,
    stages: Sequence[str | None],
    series: Mapping[str, Array],
    rules: Sequence[MonitorRule],
    *,
    params: Any = None,
    tol: float | None = None,
) -> list[Increase]:
    """Apply ``rules`` to per-step ``series`` (name → values) with ``stages``."""
    st = np.array([s if s is not None else "" for s in stages], dtype=object)
    entry = np.concatenate([[True], st[1:] != st[:-1]])
    out: list[Increase] = []
    for rule in rules:
        if rule.quantity not in series:
            continue
        vals = np.asarray(series[rule.quantity], dtype=float)
        req = np.ones(vals.shape, dtype=bool) if rule.stages is None else np.isin(st, rule.stages)
        floor = rule.floor(params) if rule.floor is not None else -np.inf
        label = None if rule.stages is None else "/".join(rule.stages)
        out.extend(
            find_increases(
                times,
                vals,
                required=req,
                tol=tol,
                floor=floor,
                quantity=rule.quantity,
                stage=label,
                segment_starts=entry,
            )
        )
    out.sort(key=lambda x: x.t_start)
    return out


def monitor_history(
    history: Sequence[Mapping[str, Any]],
    robot: int,
    controller: str,
    *,
    params: Any = None,
    tol: float | None = None,
    rules: Sequence[MonitorRule] | None = None,
) -> list[Increase]:
    """Monitor robot ``robot`` of a recorded :class:`~sandbox.sim.engine.Simulation`.

    ``history`` is ``Simulation.history`` (``record=True``): rows with ``t`` and
    per-robot ``telemetry`` dicts (``stage``, ``lyapunov``, scalars such as ``VT``).
    Rows before the first step (no telemetry yet) are skipped.
    """
    times: list[float] = []
    stages: list[str | None] = []
    series: dict[str, list[float]] = {}
    chosen = rules if rules is not None else _rules(controller)
    names = {r.quantity for r in chosen}
    for row in history:
        tel_all = row.get("telemetry")
        if not isinstance(tel_all, Sequence) or robot >= len(tel_all):
            continue
        tel = tel_all[robot]
        if not isinstance(tel, Mapping):
            continue
        times.append(float(row["t"]))
        stage = tel.get("stage")
        stages.append(None if stage is None else str(stage))
        for name in names:
            value = tel.get(name)
            series.setdefault(name, []).append(np.nan if value is None else float(value))
    if not times:
        return []
    arrays = {k: np.array(v) for k, v in series.items()}
    return monitor_series(np.array(times), stages, arrays, chosen, params=params, tol=tol)


def _rules(controller: str) -> tuple[MonitorRule, ...]:
    """The monitors ``controller``'s spec declares (the default rule if unknown)."""
    from sandbox.core.controllers import CONTROLLERS

    spec = CONTROLLERS.get(controller)
    return spec.monitors if spec is not None else DEFAULT_MONITORS
