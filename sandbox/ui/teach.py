"""The teaching side of the panel: analysis, legend, help, keyboard shortcuts.

:class:`AnalysisPanel` shows what :class:`~sandbox.ui.analysisview.AnalysisView`
computed (``analyze --json`` of the edited world): every stationary point with its
kind, position, eigenvalues of the Jacobian of ``−∇P`` and Theorem 2.2.1's test;
the conditions that apply to the controller as ✓/✗ lines with the numbers that
decide them; ``Pc`` and the share of the free space in ``M``; the basin map's
progress.  Widget callbacks only enqueue commands.
"""

from __future__ import annotations

import html
from collections.abc import Callable
from typing import Any

import viser

from sandbox.core.controllers import CONTROLLERS
from sandbox.core.controllers.channels import ClearanceRings, Marker
from sandbox.report.style import BASIN_COLORS, COLORS, ROBOT_COLORS, tint
from sandbox.session import commands as c
from sandbox.ui.analysisview import AnalysisView, point_names
from sandbox.ui.overlay_source import scene_label
from sandbox.ui.plots import lyapunov_name, set_text

__all__ = ["AnalysisPanel", "add_shortcuts", "help_text", "legend", "lyapunov_name"]


def _esc(text: object) -> str:
    return html.escape(str(text), quote=False)


def _swatch(rgb: tuple[int, int, int], text: str, glyph: str = "&#9679;") -> str:
    return f'<span style="color:#{rgb[0]:02x}{rgb[1]:02x}{rgb[2]:02x}">{glyph}</span> {text}'


def _controller_rows() -> list[str]:
    """The markers and obstacle rings the registered controllers declare, once each."""
    marks: dict[str, str] = {}
    rings: dict[str, str] = {}
    for spec in CONTROLLERS.values():
        for overlay in spec.overlays:
            if isinstance(overlay, Marker):
                ch = spec.channel(overlay.point, "point")
                assert ch is not None
                text = scene_label(ch.label)
                marks.setdefault(text, _swatch(ch.rgb, text))
            elif isinstance(overlay, ClearanceRings):
                rings.setdefault(overlay.label, _swatch(overlay.color, overlay.label, "&#9675;"))
    rows = [" · ".join(marks.values())] if marks else []
    if rings:
        rows.append(" · ".join(rings.values()) + " (dashed: where the switch reverts)")
    return rows


def legend() -> str:
    """Every overlay with its colour (and glyph); the controllers' from their specs."""
    rows = [
        _swatch((28, 78, 168), "→")
        + _swatch((226, 120, 60), "level curves of P (low → high)", "&#9644;"),
        _swatch(COLORS["repulsive"], "level curves of Pr", "&#9644;")
        + " · "
        + _swatch(COLORS["attractive"], "level curves of Pa", "&#9644;"),
        _swatch(COLORS["region"], "repelling region (clearance < D)", "&#9675;"),
        _swatch(COLORS["highlight"], "level a controller follows (Pr(qp) in stage B)", "&#9644;"),
        _swatch(COLORS["selected"], "level curve through the selected point", "&#9644;"),
        _swatch(COLORS["stationary_min"], "local minimum")
        + " · "
        + _swatch(COLORS["stationary_saddle"], "saddle", "&#9670;")
        + " · "
        + _swatch(COLORS["stationary_max"], "maximum", "&#9650;")
        + " · ◯ kink",
        _swatch(COLORS["attraction"], "region of attraction M = {P < Pc}", "&#9632;"),
        *_controller_rows(),
        _swatch(tint(ROBOT_COLORS[0], 0.25), "trail", "&#9644;")
        + " · "
        + _swatch(tint(ROBOT_COLORS[0], 0.45), "sensor range", "&#9675;")
        + " · "
        + _swatch(COLORS["goal"], "goal", "&#9678;"),
        "basin map: " + " · ".join(_swatch(v, k, "&#9632;") for k, v in BASIN_COLORS.items()),
    ]
    return "<small>" + "<br>".join(rows) + "</small>"


def help_text(description: str = "") -> str:
    text = (
        "**Drag** an obstacle or the goal (its marker or arrows) to move it; drag a robot "
        "to move its start while paused. The view stays top-down in 2-D: right-drag pans, "
        "the wheel zooms.\n\n"
        "**Keys:** Space play/pause · S step · R reset.\n\n"
        "**Analysis:** stationary points of the field the selected robot sees; click one "
        "(or pick it below) to draw the level curve through it. ✓/✗ lines are the "
        "thesis's sufficient conditions with their numbers; they update as you edit."
    )
    if description.strip():
        text += "\n\n**What to watch:** " + _esc(description.strip())
    return text


def add_shortcuts(gui: viser.GuiApi, enqueue: Callable[[c.Command], None]) -> list[Any]:
    """Space = play/pause, S = step, R = reset (viser's command palette hotkeys)."""
    out = []
    for label, key, command in (
        ("Play / pause", "space", c.TogglePlay),
        ("Step", "S", c.Step),
        ("Reset", "R", c.Reset),
    ):
        handle = gui.add_command(label, hotkey=key)  # type: ignore[arg-type]

        def fire(_: Any, make: Callable[[], c.Command] = command) -> None:
            enqueue(make())

        handle.on_trigger(fire)
        out.append(handle)
    return out


class AnalysisPanel:
    """The Analysis folder; :meth:`sync` runs on the session loop thread."""

    def __init__(self, gui: viser.GuiApi, enqueue: Callable[[c.Command], None]) -> None:
        self.enqueue = enqueue
        self._shown: object = None
        with gui.add_folder("Analysis", order=4.5):
            self.summary = gui.add_markdown("_Analysing…_")
            self.point = gui.add_dropdown(
                "Point", ["—"], hint="Select a stationary point: its level curve is drawn."
            )
            self.points = gui.add_markdown("")
            self.region = gui.add_markdown("")
            with gui.add_folder("Conditions"):
                self.conditions = gui.add_markdown("")
            self.basin = gui.add_markdown("")
        self._names: list[str] = []

        @self.point.on_update
        def _(e: Any) -> None:
            if e.client is None:
                return
            v = self.point.value
            if v == "—":
                enqueue(c.SelectPoint(None))
            elif v in self._names:
                enqueue(c.SelectPoint(self._names.index(v)))

    def sync(self, view: AnalysisView) -> None:
        r = view.result
        key = (id(r), view.busy, view.selected)
        if key != self._shown:
            self._shown = key
            self._render(view)
        progress = view.basin_progress
        if progress is None:
            set_text(self.basin, "")
        elif progress < 1.0:
            set_text(self.basin, f"_Basin map: computing… {progress:.0%}_")
        else:
            counts = ", ".join(f"{k} {v}" for k, v in (view.basin_counts or {}).items() if v)
            set_text(self.basin, f"Basin map (24 × 24 starts): {counts}")

    def _render(self, view: AnalysisView) -> None:
        r = view.result
        if r is None:
            set_text(self.summary, "_Analysing…_")
            return
        if r.error is not None:
            set_text(self.summary, f"**Analysis failed:** `{_esc(r.error)}`")
            return
        doc = r.doc
        pts = view.points
        # The scene's names (kept across edits: AnalysisView.names), the table's too.
        names = view.names if len(view.names) == len(pts) else point_names(pts)
        self._names = names
        options = ["—", *names]
        if list(self.point.options) != options:
            self.point.options = options
        want = "—" if view.selected is None else names[view.selected]
        if self.point.value != want:
            self.point.value = want  # type: ignore[misc]
        busy = " _(updating…)_" if view.busy else ""
        f = doc["field"]
        set_text(
            self.summary,
            f"Field of **{_esc(doc['robot'])}** ({_esc(doc['controller'])}): k1 = {f['k1']:g}, "
            f"k2 = {f['k2']:g}, D = {f['D']:g}, R = {f['radius']:g}. "
            f"**{len(pts)} stationary points** besides the goal ({r.wall_ms:.0f} ms){busy}",
        )
        rows = ["| | kind | position | eig(−∇²P) | Thm 2.2.1 |", "|---|---|---|---|---|"]
        for j, (p, name) in enumerate(zip(pts, names, strict=True)):
            pos = ", ".join(f"{x:.3f}" for x in p["position"])
            eig = ", ".join(f"{x:.4g}" for x in p["eigenvalues"])
            test = p.get("curvature_test") or ("kink" if not p.get("smooth", True) else "—")
            mark = "▶" if view.selected == j else ""
            kind = p["kind"].replace("_", " ")
            rows.append(f"| {mark}{name} | {kind} | ({pos}) | {eig} | {_esc(test)} |")
        set_text(self.points, "\n".join(rows) if pts else "_No stationary point but the goal._")
        pc = doc.get("centripetal_threshold")
        roa = doc.get("region_of_attraction")
        if roa is None:
            text = f"No region of attraction: {_esc(doc.get('region_of_attraction_reason'))}"
        elif pc is None:
            text = "Pc: none (no local minimum); M = all collision-free states."
        else:
            text = (
                f"**Pc = {pc:.4g}** (Lemma 2.3.3): at rest M = {{P < Pc}} (shaded green) covers "
                f"**{roa['fraction_of_free_space']:.1%}** of the free space."
            )
        set_text(self.region, text)
        lines = []
        for cond in doc.get("conditions", []):
            mark = "✓" if cond["holds"] else "✗"
            lines.append(
                f"{mark} **{_esc(cond['source'])}**: {_esc(cond['statement'])}  \n"
                f"<small>{_esc(cond['detail'])}</small>"
            )
        set_text(self.conditions, "\n\n".join(lines) or "_No condition applies._")
