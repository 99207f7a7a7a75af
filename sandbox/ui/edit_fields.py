"""Exact-value fields of the selected object (the *Edit* folder, session thread).

:class:`Fields` builds the widgets of one item of the scenario document (a vector,
a number, a choice, a check box, a list of numbers) and, on :meth:`Fields.sync`,
gives each the value in force (after an accepted or a refused edit alike).
Every widget only enqueues a :mod:`sandbox.session.edit_commands` command, validated by the
document like every edit.  :func:`motion_fields` are an obstacle's or a target's
motion (CONTRACTS.md: ``static``, ``constant_velocity``, ``waypoints``, ``sine``
eq. 5.4.1, ``samples``); :func:`start_fields` a robot's start state beyond its
position, as its model defines it (velocity; heading θ and speed v).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import viser

from sandbox.scenario.kinds import START_CLASSES
from sandbox.session import authoring as a
from sandbox.session import commands as c
from sandbox.session import edit_commands as e
from sandbox.session import motions as m

__all__ = ["Fields", "differs", "motion_fields", "reader", "start_fields"]

Read = Callable[[Any], Any]
#: Degrees per radian: angles are typed in degrees.
DEG = 180.0 / math.pi


def reader(key: str) -> Read:
    """The value at dotted ``key`` of an item (``None`` when absent)."""
    parts = key.split(".")

    def read(item: Any) -> Any:
        node = item
        for p in parts:
            if not isinstance(node, dict) or p not in node:
                return None
            node = node[p]
        return node

    return read


def differs(a_: Any, b_: Any) -> bool:
    """Whether a widget's value and the document's differ (beyond rounding)."""
    if isinstance(a_, tuple | list) and isinstance(b_, tuple | list):
        return len(a_) != len(b_) or any(
            abs(float(x) - float(y)) > 1e-9 for x, y in zip(a_, b_, strict=True)
        )
    if isinstance(a_, bool) or isinstance(b_, bool):
        return bool(a_) != bool(b_)
    if isinstance(a_, float | int) and isinstance(b_, float | int):
        return abs(float(a_) - float(b_)) > 1e-9
    return bool(a_ != b_)


class Fields:
    """The widgets of item ``index`` of ``kind``; :meth:`sync` shows the values in force."""

    def __init__(
        self,
        gui: viser.GuiApi,
        put: Callable[[c.Command], None],
        dim: int,
        kind: a.ItemKind,
        index: int,
        item: Any,
    ) -> None:
        self.gui, self.put, self.dim = gui, put, dim
        self.kind, self.index, self.item = kind, index, item
        #: Per key: the widget and how its value is read from an item.
        self.handles: dict[str, tuple[Any, Read]] = {}
        #: Typed lists (:meth:`numbers`): the document's text last shown.  They are only
        #: written when the document changes, never back over a half-typed list.
        self._typed: dict[str, str] = {}

    def _set(self, key: str, value: object) -> None:
        self.put(e.SetFields(self.kind, self.index, ((key, value),)))

    def vector(self, label: str, key: str, hint: str) -> None:
        read = reader(key)
        value = tuple(read(self.item) or (0.0,) * self.dim)
        add = self.gui.add_vector2 if self.dim == 2 else self.gui.add_vector3
        h = add(label, value, step=0.01, hint=hint)  # type: ignore[operator, arg-type]

        def changed(ev: Any) -> None:
            if ev.client is not None:
                self._set(key, [float(v) for v in h.value])

        h.on_update(changed)
        self.handles[key] = (h, lambda it: tuple(read(it)) if read(it) else None)

    def number(self, label: str, key: str, hint: str, scale: float = 1.0) -> None:
        read = reader(key)
        v = read(self.item)
        h = self.gui.add_number(label, float(v) * scale if v is not None else 0.0, step=0.01,
                                hint=hint)  # fmt: skip

        def changed(ev: Any) -> None:
            if ev.client is not None and math.isfinite(float(h.value)):
                self._set(key, round(float(h.value) / scale, 9))

        h.on_update(changed)
        self.handles[key] = (
            h,
            lambda it: None if read(it) is None else round(float(read(it)) * scale, 6),
        )

    def check(self, label: str, key: str, hint: str) -> None:
        read = reader(key)
        h = self.gui.add_checkbox(label, bool(read(self.item)), hint=hint)

        def changed(ev: Any) -> None:
            if ev.client is not None:
                self._set(key, bool(h.value))

        h.on_update(changed)
        self.handles[key] = (h, lambda it: bool(read(it)))

    def numbers(self, label: str, key: str, hint: str) -> None:
        """A list of numbers typed as ``0, 10, 20`` (a typo is refused with a notice; the
        typed text stays until the document's list changes)."""
        read = reader(key)

        def text(it: Any) -> str:
            return ", ".join(f"{float(v):g}" for v in read(it) or ())

        h = self.gui.add_text(label, text(self.item), hint=hint)

        def changed(ev: Any) -> None:
            if ev.client is None:
                return
            try:
                values = [float(v) for v in str(h.value).replace(";", ",").split(",") if v.strip()]
            except ValueError:
                self.put(c.Refused(f"{label}: numbers separated by commas, e.g. 0, 10, 20"))
                return
            self._set(key, values)

        h.on_update(changed)
        self.handles[key] = (h, text)
        self._typed[key] = text(self.item)

    def choice(
        self,
        label: str,
        key: str,
        options: list[str],
        make: Callable[[str], c.Command],
        read: Read | None = None,
    ) -> None:
        raw = reader(key)

        def get(it: Any) -> str:
            return str(read(it)) if read is not None else str(raw(it))

        current = get(self.item)
        h = self.gui.add_dropdown(label, options, initial_value=current if current in options
                                  else options[0])  # fmt: skip

        def changed(ev: Any) -> None:
            if ev.client is not None and h.value in h.options:
                self.put(make(str(h.value)))

        h.on_update(changed)
        self.handles[key] = (h, get)

    def sync(self, item: Any) -> None:
        """Every widget gets ``item``'s value (when it has one and it differs)."""
        self.item = item
        for key, (handle, read) in self.handles.items():
            value = read(item)
            if key in self._typed:
                if value == self._typed[key]:
                    continue  # unchanged: the user may be typing (a refusal keeps the text)
                self._typed[key] = value
            if value is not None and differs(handle.value, value):
                handle.value = value


def motion_fields(f: Fields, item: Any) -> None:
    """The *Motion* choice and the fields of ``item``'s motion kind (obstacle or target)."""
    kind, index, put = f.kind, f.index, f.put
    f.choice("Motion", "motion.kind", list(m.MOTION_KINDS),
             lambda v: e.SetMotion(kind, index, v), read=m.motion_kind)  # fmt: skip
    motion = m.motion_kind(item)
    if motion == "constant_velocity":
        f.vector("Velocity (m/s)", "motion.velocity", "p(t) = p0 + v·t.")
    elif motion == "sine":
        f.vector("Direction û", "motion.direction", "Direction of travel (eq. 5.4.1).")
        f.number("Speed (m/s)", "motion.speed", "Speed s' along û; thesis 0.09.")
        f.number("Amplitude A (m)", "motion.amplitude", "Amplitude A; thesis 1.0.")
        f.number("Wavenumber κ", "motion.wavenumber", "κ (rad/m); thesis 0.15.")
    elif motion == "waypoints":
        f.number("Speed (m/s)", "motion.speed", "Constant travel speed, ≥ 0.")
        f.check("Loop", "motion.loop", "Return to the start and repeat; else stop at the end.")
    elif motion == "samples":
        f.numbers("Times (s)", "motion.times", "Increasing, one per point.")
    points = m.path_points(item)
    if points:
        f.gui.add_markdown(
            f"{len(points)} {'waypoints' if motion == 'waypoints' else 'samples'}: drag "
            "their numbered handles in the scene."
        )
        add = f.gui.add_button("Add waypoint", icon=viser.Icon.PLUS)
        add.on_click(lambda ev: put(e.AddWaypoint(kind, index)) if ev.client else None)
        drop = f.gui.add_button("Remove last waypoint", icon=viser.Icon.MINUS,
                                disabled=len(points) <= 1)  # fmt: skip
        drop.on_click(lambda ev: put(e.RemoveWaypoint(kind, index)) if ev.client else None)


def start_fields(f: Fields, item: Any) -> None:
    """A robot's start fields beyond its position, as its model's start state has them."""
    model = str(reader("model.kind")(item))
    start = START_CLASSES.get(model)
    if start is None:
        return
    for name, info in start.model_fields.items():
        if name == "position":
            continue
        key, hint = f"start.{name}", str(info.description or name)
        if name == "velocity":
            f.vector("Start velocity (m/s)", key, hint)
        elif name == "heading":
            f.number("Start heading (°)", key, hint.replace("rad", "°"), DEG)
        elif name == "speed":
            f.number("Start speed (m/s)", key, hint)
        else:
            f.number(f"Start {name}", key, hint)
