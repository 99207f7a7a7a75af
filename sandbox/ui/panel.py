"""The control panel of one tab: scenario, run controls, controller, gains, overlays.

Every widget callback only enqueues a command (and ignores updates the server
made itself, whose event has no client); values the browser sends were already
checked by :mod:`sandbox.session.inputs`, and the callbacks check them again (a
dropdown value among its options).  :meth:`Panel.sync` runs on the session loop
thread and brings the widgets in line with the state: the scenario dropdown
stays on the scenario shown (a file that failed to load is not left selected),
the controller dropdown offers only the controllers that can drive the scenario's
robots and lists the others with the reason (the controllers' own rule,
:func:`~sandbox.session.live_edits.unfit`) and snaps back after a refusal, the gain
controls are regenerated when the controller changes and show the values in force.
Gain controls are :class:`~sandbox.ui.gains.GainControls`; a gain, *Default gains*,
*Theorem gains* and the controller are edits of the scenario document
(:mod:`sandbox.session.direct`), and the widgets show the setup derived from it.
"""

from __future__ import annotations

import html
from collections.abc import Callable
from typing import Any

import viser

from sandbox.core.controllers import CONTROLLERS
from sandbox.session import commands as c
from sandbox.session.inputs import symbol
from sandbox.session.live_edits import controller_choices
from sandbox.session.state import SPEEDS, SessionState
from sandbox.sim.engine import Setup
from sandbox.ui.gains import GainControls
from sandbox.ui.plots import set_flag, set_text
from sandbox.ui.replay_button import add_replay_button
from sandbox.ui.teach import help_text, legend

__all__ = ["Panel", "controller_options", "escape", "symbol"]

_OVERLAY_LABELS = {
    "composite": "Composite potential P",
    "repulsive": "Repulsive potential Pr",
    "attractive": "Attractive potential Pa",
    "telemetry": "Telemetry (planned goal, …)",
    "trails": "Trails",
    "sensors": "Sensor ranges",
    "regions": "Repelling regions",
    "stationary": "Stationary points",
    "attraction": "Region of attraction M",
    "basin": "Basin map (background)",
}


def escape(text: str) -> str:
    """Scenario text as inert Markdown (viser renders raw HTML)."""
    return html.escape(text, quote=False)


def controller_options(setup: Setup | None = None) -> list[str]:
    """The Controller dropdown's options: the registered controller kinds that can drive
    every robot of ``setup`` (every kind without one)."""
    return [kind for kind, why in controller_choices(setup).items() if why is None]


def unfit_text(setup: Setup | None) -> str:
    """The controllers the dropdown leaves out for ``setup``'s robots, each with why."""
    left = [(k, why) for k, why in controller_choices(setup).items() if why is not None]
    if not left:
        return ""
    lines = "  \n".join(f"**{escape(k)}**: {escape(why)}" for k, why in left)
    return f"<small>Not offered for these robots:  \n{lines}</small>"


def _fit_key(setup: Setup | None) -> object:
    """What the dropdown's options depend on: the registry, the models, the dimension."""
    if setup is None:
        return (tuple(CONTROLLERS), None)
    models = tuple((r.model.kind, r.model.accepts) for r in setup.robots)
    return (tuple(CONTROLLERS), models, setup.world.dim)


class Panel:
    """GUI widgets of one tab."""

    def __init__(
        self, gui: viser.GuiApi, state: SessionState, enqueue: Callable[[c.Command], None]
    ) -> None:
        self.gui = gui
        self.enqueue = enqueue
        self._controller_rev = -1
        self._gains_rev = -1
        self._scene_rev = -1
        self._choices_rev = 0
        self._gains: GainControls | None = None
        self._gains_folder: viser.GuiFolderHandle | None = None
        self._robot_ids: list[str] = []
        self._fit: object = _fit_key(state.setup)
        self.status = gui.add_markdown("**Reactive Control Sandbox**", order=0)
        self.error = gui.add_markdown("", order=1, visible=False)
        with gui.add_folder("Scenario", order=2):
            labels = [ch.label for ch in state.choices] or ["(no scenario files)"]
            self.scenario = gui.add_dropdown(
                "Scenario",
                labels,
                initial_value=state.scenario_label or labels[0],
                hint="The built-in scenarios by thesis chapter (REACTIVE_SANDBOX_SCENARIOS), "
                "then the ones saved in the work folder.",
            )
            self.title = gui.add_markdown("")
            with gui.add_folder("About this scenario", expand_by_default=False):
                self.about = gui.add_markdown("")
            with gui.add_folder("How to use", expand_by_default=False):
                self.help = gui.add_markdown(help_text())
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
            self.replay = add_replay_button(gui, state)
        with gui.add_folder("Controller", order=4) as folder:
            self.controller_folder = folder
            options = self._options(state)
            self.controller = gui.add_dropdown(
                "Controller",
                options,
                initial_value=state.controller_kind() or options[0],
                hint="The controllers that can drive this scenario's robots (the others are "
                "listed below with the reason). Another controller restarts the run at t = 0.",
            )
            self.controller_unfit = gui.add_markdown(unfit_text(state.setup))
            self.controller_about = gui.add_markdown("")
        with gui.add_folder("Overlays", order=5):
            self.overlays = {}
            for name, label in _OVERLAY_LABELS.items():
                self.overlays[name] = gui.add_checkbox(label, state.overlays[name])
            with gui.add_folder("Legend"):
                self.legend = gui.add_markdown(legend())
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
            if e.client is not None and self.scenario.value in self.scenario.options:
                put(c.LoadScenario(self.scenario.value))

        @self.speed.on_update
        def _(e: Any) -> None:
            v = self.speed.value
            if e.client is not None and v in self.speed.options:
                put(c.SetSpeed(SPEEDS[list(self.speed.options).index(v)]))

        @self.robot.on_update
        def _(e: Any) -> None:
            if e.client is not None and self.robot.value in self._robot_ids:
                put(c.SelectRobot(self._robot_ids.index(self.robot.value)))

        @self.controller.on_update
        def _(e: Any) -> None:
            if e.client is not None and self.controller.value in self.controller.options:
                put(c.SetController(self.controller.value))

        for name, box in self.overlays.items():

            def toggled(e: Any, name: str = name, box: Any = box) -> None:
                if e.client is not None:
                    put(c.SetOverlay(name, bool(box.value)))

            box.on_update(toggled)

    def sync(self, state: SessionState) -> None:
        """Bring the widgets in line with ``state`` (loop thread only)."""
        set_text(self.error, state.error or "")
        set_flag(self.error, "visible", bool(state.error))
        if state.choices_rev != self._choices_rev:  # a file was saved
            self._choices_rev = state.choices_rev
            self.scenario.options = [ch.label for ch in state.choices]
        label = state.scenario_label
        if label is not None and self.scenario.value != label and label in self.scenario.options:
            self.scenario.value = label  # type: ignore[misc]  # the scenario shown
        if state.scene_rev != self._scene_rev:
            self._scene_rev = state.scene_rev
            loaded = state.loaded
            if loaded is not None:
                text = loaded.description.strip()
                self.title.content = f"**{escape(loaded.title)}**"
                self.about.content = escape(text) or "_No description._"
                set_text(self.help, help_text(text))
            ids = [r.id for r in state.setup.robots] if state.setup else []
            self._robot_ids = ids
            self.robot.options = ids or ["—"]
            self.robot.disabled = len(ids) <= 1
        if state.setup is not None and state.setup.robots:
            rid = state.setup.robots[state.robot].id
            if self.robot.value != rid:
                self.robot.value = rid  # type: ignore[misc]
        fit = _fit_key(state.setup)
        if fit != self._fit:  # other models (or controllers): other options
            self._fit = fit
            self.controller.options = self._options(state)
            set_text(self.controller_unfit, unfit_text(state.setup))
            kind = state.controller_kind()
            if kind is not None and self.controller.value != kind:
                self.controller.value = kind  # type: ignore[misc]
        rebuilt = state.controller_rev != self._controller_rev
        if rebuilt:
            self._controller_rev = state.controller_rev
            self._rebuild_gains(state)
        if (
            self._gains is not None
            and state.setup is not None
            and state.setup.robots
            and (rebuilt or state.gains_rev != self._gains_rev)
        ):
            self._gains_rev = state.gains_rev
            self._gains.sync(state.setup.robots[state.robot].controller_params)
        speed = f"{state.speed:g}×"
        if speed in self.speed.options and self.speed.value != speed:
            self.speed.value = speed  # type: ignore[misc]
        set_flag(self.play, "disabled", state.playing or state.setup is None)
        set_flag(self.pause, "disabled", not state.playing)

    @staticmethod
    def _options(state: SessionState) -> list[str]:
        """The dropdown's options; the controller in force is always among them."""
        options = controller_options(state.setup)
        kind = state.controller_kind()
        if kind is not None and kind not in options:
            options.append(kind)
        return options or list(CONTROLLERS)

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
                self._gains = GainControls(
                    self.gui, params, lambda n, v: self.enqueue(c.SetGain(n, v))
                )
                reset = self.gui.add_button(
                    "Default gains",
                    icon=viser.Icon.ARROW_BACK_UP,
                    hint="Back to the scenario's gains (or the thesis defaults).",
                )
                reset.on_click(lambda e: self.enqueue(c.ResetGains()) if e.client else None)
                if spec.theorem_gains is not None:
                    design = self.gui.add_button(
                        "Theorem gains",
                        icon=viser.Icon.MATH_FUNCTION,
                        hint=f"Apply the thesis's gain design {spec.theorem_gains.source} "
                        "and list which conditions then hold.",
                    )
                    design.on_click(lambda e: self.enqueue(c.TheoremGains()) if e.client else None)
