"""Gain controls generated from a controller's frozen pydantic params model.

Honest by construction:

- every numeric gain has an exact number box with *no* client-side bounds, so the
  browser never clamps (and never sends) a value the user did not type; the
  server makes it an edit of the scenario document, validated with the whole
  document (:mod:`sandbox.session.direct`), and a refused value is named with its
  bounds and meaning (:func:`sandbox.session.inputs.gain_refusal`), after which the
  box shows the value in force again (:meth:`GainControls.sync`);
- beside it a slider over a practical range, logarithmic (in decades, labelled)
  where the gain's range spans two decades or more, so the default sits mid-way
  instead of at the left end;
- booleans are checkboxes, literals dropdowns; the hover hint is the field's
  description with its range, and says when a change restarts the run at t = 0 (a
  gain the law's memory holds: the params model's ``memory_gains``).
"""

from __future__ import annotations

import math
import typing
from collections.abc import Callable
from typing import Any

import viser
from pydantic import BaseModel

from sandbox.core.controllers.registry import memory_gains
from sandbox.session.inputs import bounds_text, gain_bounds, gain_label, symbol

__all__ = ["GainControls", "slider_spec"]


def slider_spec(
    default: float, value: float, lo: float | None, hi: float | None, open_lo: bool
) -> tuple[bool, float, float, float]:
    """``(log, min, max, step)`` of a gain's slider; a log slider's range is in decades."""
    ref = max(abs(default), abs(value), 1e-6)
    if lo is not None and lo >= 0.0:
        a = max(lo, ref / 100.0) if lo > 0 or open_lo else ref / 100.0
        b = min(hi if hi is not None else math.inf, ref * 100.0)
        if b / max(a, 1e-300) >= 100.0:
            ea, eb = math.log10(a), math.log10(b)
            if open_lo and lo is not None and 10**ea <= lo:
                ea += 0.01
            return True, round(ea, 2), round(eb, 2), 0.01
    a = lo if lo is not None else min(0.0, value) - ref
    b = hi if hi is not None else max(value, default) + 10.0 * ref
    a, b = min(a, value), max(b, value)
    step = 10.0 ** math.floor(math.log10(max((b - a) / 200.0, 1e-9)))
    if open_lo and lo is not None and a <= lo:
        a = lo + step
    return False, float(a), float(b), float(step)


def _from_log(e: float) -> float:
    return float(f"{10.0**e:.3g}")


class GainControls:
    """The controls of one params model; ``enqueue(name, value)`` on user edits only."""

    def __init__(
        self, gui: viser.GuiApi, params: BaseModel, on_change: Callable[[str, object], None]
    ) -> None:
        self.handles: list[Any] = []
        self._rows: dict[str, tuple[Any, Any | None, bool]] = {}
        model = type(params)
        held = memory_gains(model)
        for name, info in model.model_fields.items():
            value = getattr(params, name)
            label = gain_label(name)
            lo, hi, open_lo, open_hi = gain_bounds(model, name)
            hint = info.description or name
            if lo is not None or hi is not None:
                hint += f"  Range {bounds_text((lo, hi, open_lo, open_hi))}."
            if name in held:
                hint += "  The law's memory holds it: a change restarts the run at t = 0."
            ann = info.annotation
            args = typing.get_args(ann)
            box: Any
            if isinstance(value, bool):
                box = gui.add_checkbox(label, value, hint=hint)
                self._wire(box, name, on_change, ())
                self._rows[name] = (box, None, False)
            elif typing.get_origin(ann) is typing.Literal:
                box = gui.add_dropdown(
                    label, [str(a) for a in args], initial_value=str(value), hint=hint
                )
                self._wire(box, name, on_change, args)
                self._rows[name] = (box, None, False)
            elif isinstance(value, (int, float)) and math.isfinite(float(value)):
                integer = ann is int
                box = gui.add_number(label, value, step=1 if integer else 0.001, hint=hint)
                self._wire(box, name, on_change, ())
                default = info.default if isinstance(info.default, (int, float)) else value
                log, mn, mx, step = slider_spec(float(default), float(value), lo, hi, open_lo)
                slider = self._slider(gui, name, value, log, mn, mx, step, integer, on_change)
                self._rows[name] = (box, slider, log)
            else:
                gui.add_markdown(f"`{name}` = `{value}` (not editable here)")
                continue
            self.handles.append(box)

    def _slider(
        self,
        gui: viser.GuiApi,
        name: str,
        value: float,
        log: bool,
        mn: float,
        mx: float,
        step: float,
        integer: bool,
        on_change: Callable[[str, object], None],
    ) -> Any:
        sym = symbol(name)
        if log:
            marks = tuple(
                (float(k), f"{10.0**k:g}") for k in range(math.ceil(mn), math.floor(mx) + 1)
            )
            pos = min(max(math.log10(max(value, 1e-300)), mn), mx)
            h = gui.add_slider(
                f"log₁₀ {sym}", mn, mx, step, pos, marks=marks,
                hint=f"{sym} on a logarithmic scale (one tick per decade); the box above is exact.",
            )  # fmt: skip
        else:
            pos = min(max(value, mn), mx)
            if integer:
                h = gui.add_slider(f"↔ {sym}", int(mn), int(mx), 1, int(pos))
            else:
                h = gui.add_slider(f"↔ {sym}", mn, mx, step, pos)

        def moved(event: Any) -> None:
            if event.client is None:
                return
            v = float(h.value)
            on_change(name, _from_log(v) if log else (int(v) if integer else v))

        h.on_update(moved)
        return h

    @staticmethod
    def _wire(h: Any, name: str, on_change: Callable[[str, object], None], literal: tuple) -> None:
        def changed(event: Any) -> None:
            if event.client is None:
                return
            v = h.value
            if literal and isinstance(v, str):
                v = next((a for a in literal if str(a) == v), v)
            on_change(name, v)

        h.on_update(changed)

    def sync(self, params: BaseModel) -> None:
        """Show the values in force (after a refusal, or an edit from the slider)."""
        for name, (box, slider, log) in self._rows.items():
            value = getattr(params, name, None)
            if value is None:
                continue
            shown = str(value) if isinstance(box.value, str) else value
            if box.value != shown:
                box.value = shown
            if slider is None or isinstance(value, bool):
                continue
            v = float(value)
            pos = math.log10(max(v, 1e-300)) if log else v
            pos = min(max(pos, slider.min), slider.max)
            if log and abs(_from_log(float(slider.value)) - v) <= 1e-9 * max(1.0, abs(v)):
                continue  # the slider is where the user put it
            if abs(float(slider.value) - pos) > 1e-12:
                slider.value = round(pos, 2) if log else pos
