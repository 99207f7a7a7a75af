"""Live plots (uPlot) and the status line of one tab.

Three plots of the selected robot against simulated time (a numeric x axis, not
dates): the controller's Lyapunov function ``V(t)``, the clearance to the nearest
obstacle with the repelling range ``D`` of the field the spec declares, and the
speed with its bound ``v̄``; for a law that tracks, the scalar channel its spec
names ``tracked`` (the distance to the target; Ch. 6: the formation error
``‖Oµ − Odµ‖``).  The
status line shows time, play state, achieved speed, the selected robot's stage, how
many robots collided and reached their goal, and the latest events.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import viser
import viser.uplot as up

from sandbox.core.analysis.field import controller_field
from sandbox.core.controllers import CONTROLLERS
from sandbox.session.state import PLOT_COLUMNS, SessionState

__all__ = ["Plots", "lyapunov_name", "set_text", "status_text", "thin"]

_COL = {name: i for i, name in enumerate(PLOT_COLUMNS)}
_PERIOD = 0.25  # seconds between plot refreshes
#: Points sent per series: about one per pixel column of a docked plot.
_POINTS = 320


#: The dashed grey line of a bound (D, v̄) beside its measured quantity.
_BOUND: up.Series = {"stroke": "#999999", "width": 1, "dash": (6.0, 4.0)}
#: The stage index as a step line on the V plot (each step is a switch).
_STAGE: up.Series = {"stroke": "#d62728", "width": 1.5, "dash": (3.0, 3.0)}


def _empty() -> tuple[np.ndarray, ...]:
    return (np.zeros(1), np.zeros(1))


def status_text(state: SessionState) -> str:
    """The Markdown status line: time, play state, the selected robot's stage (named by
    its robot), collisions and how many robots reached their goal (a ✓ only when all)."""
    sim, setup = state.sim, state.setup
    if sim is None or setup is None:
        return "**No scenario loaded**"
    if state.playing:
        run = f"▶ playing {state.speed:g}×"
        if state.effective_speed < 0.8 * state.speed:
            run += f" (achieving {state.effective_speed:.2g}×)"
    elif state.finished:
        run = "■ finished"
    else:
        run = "❚❚ paused"
    parts = [f"**t = {sim.t:.2f} s**", run]
    tel = state.telemetry_of(state.robot)
    if tel is not None and setup.robots:
        telemetry, k = tel
        names = telemetry.stage_names
        if names:
            rid = setup.robots[min(state.robot, len(setup.robots) - 1)].id
            parts.append(f"{rid}: stage **{names[int(telemetry.stage[k])]}**")
    parts.extend(_outcomes(sim.collided, sim.time_to_goal))
    text = " · ".join(parts)
    if state.events:
        text += "\n\n" + "  \n".join(state.events[-3:])
    return text


def _outcomes(collided: np.ndarray, time_to_goal: np.ndarray) -> list[str]:
    """``⚠ k collided`` (if any) and ``m/n reached``, ``✓ n/n reached`` when all are."""
    n = len(time_to_goal)
    n_col = int(np.count_nonzero(collided))
    n_goal = int(np.count_nonzero(np.isfinite(time_to_goal)))
    out = [f"⚠ **{n_col} collided**"] if n_col else []
    if n:
        out.append(f"✓ {n_goal}/{n} reached" if n_goal == n else f"{n_goal}/{n} reached")
    return out


def lyapunov_name(kind: str | None, spec: Any = None) -> str:
    """The Lyapunov function a controller reports, with its equation (its spec's)."""
    if spec is None and kind is not None:
        spec = CONTROLLERS.get(kind)
    named = getattr(spec, "lyapunov", None)
    return named if isinstance(named, str) and named else "V reported by the controller"


def set_text(handle: Any, text: str) -> None:
    """Assign a markdown handle's content only when it changes (no re-parse, no message)."""
    if handle.content != text:
        handle.content = text


def set_flag(handle: Any, name: str, value: bool) -> None:
    """Assign a GUI handle's ``visible``/``disabled`` only when it changes (viser's
    setter costs ~70 µs even when the value is the same)."""
    if getattr(handle, name) != value:
        setattr(handle, name, value)


def thin(data: np.ndarray, n: int) -> np.ndarray:
    """At most ``n`` evenly spaced columns of ``data``, always keeping the last."""
    m = data.shape[1]
    if m <= n:
        return data
    idx = np.unique(np.concatenate([np.linspace(0, m - 1, n).astype(int), [m - 1]]))
    return data[:, idx]


class Plots:
    """The plots folder; only the session loop thread calls :meth:`update`."""

    def __init__(self, gui: viser.GuiApi) -> None:
        self.gui = gui
        self._last = 0.0
        self._key: object = None
        self._sent: object = None
        axes_x: up.Axis = {"label": "t (s)", "size": 34}
        x_scale: dict[str, up.Scale] = {"x": {"time": False}}

        def plot(content: tuple[Any, tuple[up.Series, ...]], title: str) -> Any:
            data, series = content
            return gui.add_uplot(
                data,
                ({"label": "t"}, *series),
                title=title,
                scales=x_scale,
                axes=(axes_x, {"size": 48}),
                aspect=1.8,
                padding=(14, 18, 0, 4),
            )

        with gui.add_folder("Plots", order=3.5):
            self.lyapunov = plot(
                (
                    (np.zeros(1), np.zeros(1), np.zeros(1)),
                    (
                        {"label": "V", "stroke": "#1f5fbf", "width": 2},
                        {**_STAGE, "label": "stage (step = switch)"},
                    ),
                ),
                "Lyapunov function V(t)",
            )
            self.lyapunov_note = gui.add_markdown("")
            self.distance = plot(
                (
                    (np.zeros(1), np.zeros(1)),
                    ({"label": "distance", "stroke": "#7b3fa0", "width": 2},),
                ),
                "Distance to the target, or the spec's tracked error (m)",
            )
            self.clearance = plot(
                (
                    (np.zeros(1), np.zeros(1), np.zeros(1)),
                    (
                        {"label": "clearance", "stroke": "#e0682a", "width": 2},
                        {**_BOUND, "label": "D"},
                    ),
                ),
                "Clearance to nearest obstacle (m)",
            )
            self.speed = plot(
                (
                    (np.zeros(1), np.zeros(1), np.zeros(1)),
                    (
                        {"label": "speed", "stroke": "#168f46", "width": 2},
                        {**_BOUND, "label": "bound"},
                    ),
                ),
                "Speed ‖v‖ and its bound (m/s)",
            )
        with gui.add_folder("Events", order=7, expand_by_default=False):
            self.events = gui.add_markdown("_none yet_")

    def update(self, state: SessionState, now: float) -> None:
        """Refresh the plots at most every 0.2 s, and whenever the run restarts."""
        if not state.plots:
            return
        key = (state.reset_rev, state.robot, state.scene_rev)
        if key == self._key and now - self._last < _PERIOD:
            return
        i = min(state.robot, len(state.plots) - 1)
        data = state.plots[i].columns()
        if data.shape[1] == 0:
            return
        sent = (key, data.shape[1], float(data[0, -1]))
        if sent == self._sent:
            return  # nothing new (paused): send nothing
        self._key, self._last, self._sent = key, now, sent
        data = thin(data, _POINTS)
        t = data[_COL["t"]]
        assert state.setup is not None
        robot = state.setup.robots[i]
        v, stage = data[_COL["V"]], data[_COL["stage"]]
        names = robot.controller.stage_names
        finite = np.isfinite(v)
        top = float(np.max(v[finite])) if np.any(finite) else 1.0  # V may be +inf
        steps = stage / max(1, len(names) - 1) * top if len(names) > 1 else np.full_like(t, np.nan)
        self._set(self.lyapunov, t, [v, np.where(np.isfinite(steps), steps, 0.0)])
        kind = robot.controller.kind
        stages = (
            f" Stages: {' → '.join(names)} (dashed red, one step per switch)."
            if len(names) > 1
            else ""
        )
        set_text(
            self.lyapunov_note,
            f"<small>V: {lyapunov_name(kind, robot.controller)}.{stages}</small>",
        )
        set_flag(self.distance, "visible", robot.controller.tracked is not None)
        if self.distance.visible:
            self._set(self.distance, t, [data[_COL["distance"]]])
        D = controller_field(robot.controller_params, kind).D
        clear = data[_COL["clearance"]]
        set_flag(self.clearance, "visible", bool(np.any(np.isfinite(clear))))
        self._set(self.clearance, t, [clear, np.full_like(t, D)])
        self._set(self.speed, t, [data[_COL["speed"]], data[_COL["max_speed"]]])
        log = state.events[-40:]
        set_text(self.events, "  \n".join(reversed(log)) if log else "_none yet_")

    @staticmethod
    def _set(handle: viser.GuiUplotHandle, t: np.ndarray, ys: list[np.ndarray]) -> None:
        ok = np.isfinite(ys[0])
        if not np.any(ok):
            handle.data = (np.zeros(1), *[np.zeros(1) for _ in ys])
            return
        cols = [np.where(np.isfinite(y[ok]), y[ok], np.nan) for y in ys]
        cols = [np.nan_to_num(y, nan=float(np.nanmax(cols[0]))) for y in cols]
        handle.data = (t[ok], *cols)
