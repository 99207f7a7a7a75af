"""Every value a browser sends is checked on the server before anything uses it.

Two layers:

- :func:`value_refusal` says why a GUI update is refused: a value of the wrong type
  (a string where a number belongs), a non-finite number, a dropdown value not among
  its options or a slider value outside its range.  The UI's guard in front of
  viser's own handler of GUI updates (:func:`sandbox.ui.tab.install_gui_guard`) asks
  it, so such a value never reaches the widget or its callbacks.
- :func:`gain_refusal` checks a typed gain against its controller's pydantic
  model and says, in one line, why it is refused: the gain, its bounds and its
  thesis meaning (never pydantic's raw message with a URL); :func:`checked_gain`
  gives the new params instead when the gain is accepted.  A scenario loaded from a
  file validates a gain with its whole document
  (:mod:`sandbox.session.direct`), and a refusal is worded by :func:`gain_refusal`.
"""

from __future__ import annotations

import math
from typing import Any

import annotated_types as at
from pydantic import BaseModel, ValidationError

__all__ = [
    "Bounds",
    "bounds_text",
    "checked_gain",
    "gain_bounds",
    "gain_label",
    "gain_refusal",
    "value_refusal",
]

#: ``(lo, hi, open_lo, open_hi)``; ``None`` for an absent bound.
Bounds = tuple[float | None, float | None, bool, bool]

_GREEK = {
    "alpha": "α", "beta": "β", "gamma": "γ", "delta": "δ", "epsilon": "ε", "zeta": "ζ",
    "eta": "η", "theta": "θ", "kappa": "κ", "lambda": "λ", "mu": "μ", "xi": "ξ",
    "rho": "ρ", "sigma": "σ", "tau": "τ", "phi": "φ", "omega": "ω", "Delta": "Δ",
}  # fmt: skip


def symbol(name: str) -> str:
    """The thesis symbol an ASCII gain name spells: ``xi`` → ``ξ``, ``lambda1`` → ``λ1``."""
    head = name.rstrip("0123456789_")
    tail = name[len(head) :].lstrip("_")
    return _GREEK[head] + tail if head in _GREEK else name


def gain_label(name: str) -> str:
    sym = symbol(name)
    return name if sym == name else f"{name} ({sym})"


def gain_bounds(model: type[BaseModel], name: str) -> Bounds:
    """The ``gt``/``ge``/``lt``/``le`` bounds of field ``name`` of ``model``."""
    lo = hi = None
    open_lo = open_hi = False
    for m in model.model_fields[name].metadata:
        if isinstance(m, at.Gt):
            lo, open_lo = float(m.gt), True  # type: ignore[arg-type]
        elif isinstance(m, at.Ge):
            lo = float(m.ge)  # type: ignore[arg-type]
        elif isinstance(m, at.Lt):
            hi, open_hi = float(m.lt), True  # type: ignore[arg-type]
        elif isinstance(m, at.Le):
            hi = float(m.le)  # type: ignore[arg-type]
    return lo, hi, open_lo, open_hi


def bounds_text(b: Bounds) -> str:
    lo, hi, open_lo, open_hi = b
    left = "(" if open_lo or lo is None else "["
    right = ")" if open_hi or hi is None else "]"
    return f"{left}{'−∞' if lo is None else f'{lo:g}'}, {'∞' if hi is None else f'{hi:g}'}{right}"


def _inside(x: float, b: Bounds) -> bool:
    lo, hi, open_lo, open_hi = b
    if lo is not None and (x <= lo if open_lo else x < lo):
        return False
    return not (hi is not None and (x >= hi if open_hi else x > hi))


def _shown(value: object) -> str:
    if isinstance(value, float):
        return f"{value:g}"
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "…"


def gain_refusal(params: BaseModel, name: str, value: object) -> str | None:
    """Why ``value`` cannot be gain ``name`` of ``params`` (one line), or ``None``."""
    checked = checked_gain(params, name, value)
    return checked if isinstance(checked, str) else None


def checked_gain(params: BaseModel, name: str, value: object) -> BaseModel | str:
    """``params`` with gain ``name`` set to ``value`` (validated by its model), or why
    it cannot be (one line: the gain, its bounds and its thesis meaning)."""
    model = type(params)
    if name not in model.model_fields:
        return f"this controller has no gain {name!r}"
    info = model.model_fields[name]
    label = gain_label(name)
    meaning = (info.description or "").strip()
    current = getattr(params, name)
    if isinstance(current, bool):
        if not isinstance(value, bool):
            return f"{label} must be on or off, not {_shown(value)}"
    elif isinstance(current, (int, float)):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return f"{label} must be a number, not {_shown(value)}"
        if not math.isfinite(float(value)):
            return f"{label} must be a finite number, not {_shown(value)}"
        b = gain_bounds(model, name)
        if not _inside(float(value), b):
            return f"{label} = {_shown(float(value))} refused: {label} must be in {bounds_text(b)} — {meaning}"
    try:
        return model(**{**params.model_dump(), name: value})
    except ValidationError as e:
        first = e.errors(include_url=False)[0]
        msg = str(first.get("msg", "invalid")).removeprefix("Value error, ")
        return f"{label} = {_shown(value)} refused: {msg}"


def value_refusal(handle: Any, prop: str, value: object) -> str | None:
    """Why a browser's update ``{prop: value}`` of GUI ``handle`` is refused, or ``None``."""
    label = getattr(handle, "label", None) or "a control"
    if prop != "value":
        return None if prop in ("expand_by_default",) else f"{label}: {prop!r} is not editable"
    current = handle.value
    if isinstance(current, bool):
        return None if isinstance(value, bool) else f"{label}: expected on/off, got {_shown(value)}"
    if isinstance(current, str):
        if not isinstance(value, str):
            return f"{label}: expected text, got {_shown(value)}"
        options = getattr(handle, "options", None)
        if options is not None and value not in options:
            return f"{label}: {_shown(value)} is not one of its options"
        return None
    if isinstance(current, (int, float)):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return f"{label}: expected a number, got {_shown(value)}"
        if not math.isfinite(float(value)):
            return f"{label}: {_shown(value)} is not a finite number"
        lo, hi = getattr(handle, "min", None), getattr(handle, "max", None)
        slider = type(handle).__name__.startswith("GuiSlider")
        if slider and lo is not None and hi is not None and not lo <= float(value) <= hi:
            return f"{label}: {_shown(value)} is outside {lo:g} … {hi:g}"
        return None
    if isinstance(current, tuple):
        if not isinstance(value, (list, tuple)) or len(value) != len(current):
            return f"{label}: expected {len(current)} values, got {_shown(value)}"
        for v in value:
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                return f"{label}: {_shown(value)} is not {len(current)} finite numbers"
    return None
