"""The control panel of one tab: scenario, run controls, controller, gains, overlays.

Every widget callback only enqueues a command (and ignores updates the server
made itself, whose event has no client).  :meth:`Panel.sync` runs on the session
loop thread and brings the widgets in line with the state: the controller
dropdown snaps back after a refusal, the gain controls are regenerated when the
controller changes.

Gain controls are generated from the controller's frozen pydantic params model:
the label is the field name with its thesis symbol, the range comes from the
``gt``/``ge``/``lt``/``le`` bounds, the description is the hover hint.  Floats and
ints get sliders (over a practical sub-range when the bounds span more than
three decades around the default; the number box beside the slider is exact),
booleans checkboxes and literals dropdowns.
"""

from __future__ import annotations

import html
import math
import typing
from collections.abc import Callable
from typing import Any

import annotated_types as at
import numpy as np
import viser
from pydantic import BaseModel

from sandbox.core.controllers import CONTROLLERS
from sandbox.ui import commands as c
from sandbox.ui.state import SPEEDS, SessionState
from sandbox.ui.style import COLORS

__all__ = ["Panel", "gain_widgets", "symbol"]

_GREEK = {
    "alpha": "α", "beta": "β", "gamma": "γ", "delta": "δ", "epsilon": "ε", "zeta": "ζ",
    "eta": "η", "theta": "θ", "kappa": "κ", "lambda": "λ", "mu": "μ", "xi": "ξ",
    "rho": "ρ", "sigma": "σ", "tau": "τ", "phi": "φ", "omega": "ω", "Delta": "Δ",
}  # fmt: skip
_OVERLAY_LABELS = {
    "composite": "Composite potential P",
    "repulsive": "Repulsive potential Pr",
    "attractive": "Attractive potential Pa",
    "telemetry": "Telemetry (planned goal, …)",
    "trails": "Trails",
    "sensors": "Sensor ranges",
    "regions": "Repelling regions",
    "stationary": "Stationary points",
}


def _dot(rgb: tuple[int, int, int], text: str) -> str:
    return f'<span style="color:#{rgb[0]:02x}{rgb[1]:02x}{rgb[2]:02x}">&#9679;</span> {text}'


LEGEND = (
    "<small>Level curves of P: blue (low, near the goal) to red (high). "
    + _dot(COLORS["region"], "repelling region (clearance < D, robot radius added)")
    + " · "
    + _dot(COLORS["highlight"], "level a controller follows (e.g. Pr(qp) in stage B)")
    + "<br>Stationary points of P: "
    + _dot(COLORS["stationary_min"], "local minimum")
    + " · "
    + _dot(COLORS["stationary_saddle"], "saddle")
    + " · "
    + _dot(COLORS["stationary_max"], "maximum")
    + "</small>"
)


def escape(text: str) -> str:
    """Scenario text as inert Markdown (viser renders raw HTML)."""
    return html.escape(text, quote=False)


def symbol(name: str) -> str:
    """The thesis symbol an ASCII gain name spells: ``xi`` → ``ξ``, ``lambda1`` → ``λ1``."""
    head = name.rstrip("0123456789_")
    tail = name[len(head) :].lstrip("_")
    if head in _GREEK:
        return _GREEK[head] + tail
    return name


def _nice(x: float) -> float:
    """The 1-2-5 number at or below ``x``."""
    if x <= 0 or not math.isfinite(x):
        return 0.01
    mag = 10.0 ** math.floor(math.log10(x))
    for m in (5.0, 2.0, 1.0):
        if m * mag <= x:
            return m * mag
    return mag


def _bounds(info: Any) -> tuple[float | None, float | None, bool]:
    lo = hi = None
    open_lo = False
    for m in info.metadata:
        if isinstance(m, at.Gt):
            lo, open_lo = float(m.gt), True  # type: ignore[arg-type]
        elif isinstance(m, at.Ge):
            lo = float(m.ge)  # type: ignore[arg-type]
        elif isinstance(m, at.Lt):
            hi = float(m.lt)  # type: ignore[arg-type]
        elif isinstance(m, at.Le):
            hi = float(m.le)  # type: ignore[arg-type]
    return lo, hi, open_lo


def slider_range(
    default: float, value: float, lo: float | None, hi: float | None, open_lo: bool, integer: bool
) -> tuple[float, float, float]:
    """``(min, max, step)`` of a gain slider.

    The slider covers the bounds when they are within a decade or so of the default,
    else a practical range ``[default/10, 10·default]`` (always including the
    current value); scenario files accept the full range.
    """
    ref = max(abs(default), abs(value), 1e-3)
    lo_use = max(lo if lo is not None else min(0.0, value), -10.0 * ref)
    hi_use = min(hi if hi is not None else np.inf, 10.0 * ref)
    step = 1.0 if integer else _nice((hi_use - lo_use) / 1000.0)
    if open_lo and lo is not None and lo_use <= lo:
        lo_use = lo + step
    lo_use = min(lo_use, value)
    hi_use = max(hi_use, value, lo_use + step)
    return float(lo_use), float(hi_use), float(step)


def gain_widgets(
    gui: viser.GuiApi, params: BaseModel, on_change: Callable[[str, object], None]
) -> list[Any]:
    """Controls for every field of ``params``; ``on_change(name, value)`` on user edits."""
    handles: list[Any] = []
    model = type(params)
    for name, info in model.model_fields.items():
        value = getattr(params, name)
        sym = symbol(name)
        label = name if sym == name else f"{name} ({sym})"
        lo, hi, open_lo = _bounds(info)
        hint = info.description or name
        if lo is not None or hi is not None:
            left = "(" if open_lo else "["
            hint += (
                f"  Range {left}{lo if lo is not None else '−∞'}, {hi if hi is not None else '∞'}]."
            )
        ann = info.annotation
        args = typing.get_args(ann)
        h: Any
        if isinstance(value, bool):
            h = gui.add_checkbox(label, value, hint=hint)
        elif typing.get_origin(ann) is typing.Literal:
            h = gui.add_dropdown(label, [str(a) for a in args], initial_value=str(value), hint=hint)
        elif isinstance(value, (int, float)) and math.isfinite(float(value)):
            integer = isinstance(value, int) and not isinstance(value, bool) and ann is int
            default = info.default if isinstance(info.default, (int, float)) else value
            mn, mx, step = slider_range(float(default), float(value), lo, hi, open_lo, integer)
            if integer:
                h = gui.add_slider(label, int(mn), int(mx), 1, int(value), hint=hint)
            else:
                h = gui.add_slider(label, mn, mx, step, float(value), hint=hint)
        else:
            gui.add_markdown(f"`{name}` = `{value}` (not editable here)")
            continue

        def changed(event: Any, name: str = name, literal: tuple = args, h: Any = h) -> None:
            if event.client is None:
                return
            v = h.value
            if literal and isinstance(v, str):
                v = next((a for a in literal if str(a) == v), v)
            on_change(name, v)

        h.on_update(changed)
        handles.append(h)
    return handles


class Panel:
    """GUI widgets of one tab."""

    def __init__(
        self, gui: viser.GuiApi, state: SessionState, enqueue: Callable[[c.Command], None]
    ) -> None:
        self.gui = gui
        self.enqueue = enqueue
        self._controller_rev = -1
        self._scene_rev = -1
        self._gains: list[Any] = []
        self._gains_folder: viser.GuiFolderHandle | None = None
        self._robot_ids: list[str] = []
        self.status = gui.add_markdown("**Reactive Control Sandbox**", order=0)
        self.error = gui.add_markdown("", order=1, visible=False)
        with gui.add_folder("Scenario", order=2):
            labels = [ch.label for ch in state.choices] or ["(no scenario files)"]
            self.scenario = gui.add_dropdown(
                "Scenario",
                labels,
                initial_value=state.scenario_label or labels[0],
                hint="Scenario files in the scenario directory (REACTIVE_SANDBOX_SCENARIOS).",
            )
            self.title = gui.add_markdown("")
            with gui.add_folder("About this scenario", expand_by_default=False):
                self.about = gui.add_markdown("")
        with gui.add_folder("Run", order=3):
            self.play = gui.add_button("Play", icon=viser.Icon.PLAYER_PLAY, color="green")
            self.pause = gui.add_button("Pause", icon=viser.Icon.PLAYER_PAUSE)
            self.step = gui.add_button("Step", icon=viser.Icon.PLAYER_TRACK_NEXT,
                                       hint="Advance one time step dt (pauses).")  # fmt: skip
            self.reset = gui.add_button("Reset", icon=viser.Icon.REFRESH,
                                        hint="Back to t = 0 with the edited world and gains.")  # fmt: skip
            self.speed = gui.add_dropdown(
                "Speed",
                [f"{s:g}×" for s in SPEEDS],
                initial_value="1×",
                hint="Simulated seconds per real second.",
            )
            self.robot = gui.add_dropdown("Robot", ["—"], hint="Robot shown in plots and field.")
            self.view = gui.add_button(
                "Reset view", icon=viser.Icon.FOCUS_CENTERED, hint="Frame the scene again."
            )
        with gui.add_folder("Controller", order=4) as folder:
            self.controller_folder = folder
            self.controller = gui.add_dropdown(
                "Controller",
                list(CONTROLLERS),
                initial_value=state.controller_kind() or next(iter(CONTROLLERS)),
                hint="Every registered controller; one that cannot drive the robot is refused.",
            )
            self.controller_about = gui.add_markdown("")
        with gui.add_folder("Overlays", order=5):
            self.overlays = {}
            for name, label in _OVERLAY_LABELS.items():
                self.overlays[name] = gui.add_checkbox(label, state.overlays[name])
            gui.add_markdown(LEGEND)
        self._wire()

    def _wire(self) -> None:
        put = self.enqueue
        self.play.on_click(lambda e: put(c.Play()) if e.client else None)
        self.pause.on_click(lambda e: put(c.Pause()) if e.client else None)
        self.step.on_click(lambda e: put(c.Step()) if e.client else None)
        self.reset.on_click(lambda e: put(c.Reset()) if e.client else None)
        self.view.on_click(lambda e: put(c.ResetView()) if e.client else None)

        @self.scenario.on_update
        def _(e: Any) -> None:
            if e.client is not None:
                put(c.LoadScenario(self.scenario.value))

        @self.speed.on_update
        def _(e: Any) -> None:
            if e.client is not None:
                put(c.SetSpeed(float(self.speed.value.rstrip("×"))))

        @self.robot.on_update
        def _(e: Any) -> None:
            if e.client is not None and self.robot.value in self._robot_ids:
                put(c.SelectRobot(self._robot_ids.index(self.robot.value)))

        @self.controller.on_update
        def _(e: Any) -> None:
            if e.client is not None:
                put(c.SetController(self.controller.value))

        for name, box in self.overlays.items():

            def toggled(e: Any, name: str = name, box: Any = box) -> None:
                if e.client is not None:
                    put(c.SetOverlay(name, bool(box.value)))

            box.on_update(toggled)

    def sync(self, state: SessionState) -> None:
        """Bring the widgets in line with ``state`` (loop thread only)."""
        self.error.content = state.error or ""
        self.error.visible = bool(state.error)
        if state.scene_rev != self._scene_rev:
            self._scene_rev = state.scene_rev
            if state.scenario_label is not None:
                self.scenario.value = state.scenario_label  # type: ignore[misc]
            loaded = state.loaded
            if loaded is not None:
                text = loaded.description.strip()
                self.title.content = f"**{escape(loaded.title)}**"
                self.about.content = escape(text) or "_No description._"
            ids = [r.id for r in state.setup.robots] if state.setup else []
            self._robot_ids = ids
            self.robot.options = ids or ["—"]
            self.robot.disabled = len(ids) <= 1
        if state.setup is not None and state.setup.robots:
            rid = state.setup.robots[state.robot].id
            if self.robot.value != rid:
                self.robot.value = rid  # type: ignore[misc]
        if state.controller_rev != self._controller_rev:
            self._controller_rev = state.controller_rev
            self._rebuild_gains(state)
        speed = f"{state.speed:g}×"
        if speed in self.speed.options and self.speed.value != speed:
            self.speed.value = speed  # type: ignore[misc]
        self.play.disabled = state.playing or state.setup is None
        self.pause.disabled = not state.playing

    def _rebuild_gains(self, state: SessionState) -> None:
        kind = state.controller_kind()
        if kind is None or state.setup is None:
            return
        if self.controller.value != kind:
            self.controller.value = kind  # type: ignore[misc]
        spec = CONTROLLERS[kind]
        self.controller_about.content = (
            f"**{spec.title}** — {spec.chapter}\n\n{spec.description}".strip()
        )
        if self._gains_folder is not None:
            self._gains_folder.remove()
        params = state.setup.robots[state.robot].controller_params
        with self.controller_folder:
            self._gains_folder = self.gui.add_folder(f"Gains ({kind})")
            with self._gains_folder:
                self._gains = gain_widgets(
                    self.gui, params, lambda n, v: self.enqueue(c.SetGain(n, v))
                )
                reset = self.gui.add_button(
                    "Default gains",
                    icon=viser.Icon.ARROW_BACK_UP,
                    hint="Back to the scenario's gains (or the thesis defaults).",
                )
                reset.on_click(lambda e: self.enqueue(c.ResetGains()) if e.client else None)
