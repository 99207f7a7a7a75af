"""Validation faults: one problem of a scenario, located by a JSON path.

Every check of the scenario format produces :class:`Fault` values.  Pydantic's
errors are converted to faults by :func:`faults_from_errors`, which

- turns a pydantic location such as ``('obstacles', 2, 'circle', 'radius')`` into
  the JSON path ``obstacles[2].radius`` (the tags of discriminated unions, here
  ``'circle'``, are dropped: they are not keys of the document), and
- rewrites pydantic's messages in the terse style of the rest of the checks
  (``Input should be greater than 0`` → ``must be > 0``).

:func:`raise_faults` goes the other way: it raises a pydantic ``ValidationError``
carrying faults, so a validator deep in the model tree can report several faults,
each at its own location.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from pydantic_core import InitErrorDetails, PydanticCustomError, ValidationError

from sandbox.scenario.limits import ID_PATTERN

__all__ = [
    "FAULT_TYPE",
    "Fault",
    "Loc",
    "document_order",
    "faults_from_errors",
    "format_path",
    "merge_faults",
    "raise_faults",
]

Loc = tuple[str | int, ...]

#: The pydantic error type of a converted fault; its message is final.
FAULT_TYPE = "scenario"

#: Which discriminated union a parent key holds, for "unknown shape …" messages.
_UNION_NAMES: Mapping[str, str] = {
    "obstacles": "shape",
    "motion": "motion kind",
    "model": "robot model kind",
    "controller": "controller kind",
}


@dataclass(frozen=True, order=True)
class Fault:
    """One problem: where (``loc``, keys and list indices) and what (``message``)."""

    loc: Loc
    message: str

    @property
    def path(self) -> str:
        """The JSON path of :attr:`loc`, e.g. ``obstacles[2].radius`` (``$``: the root)."""
        return format_path(self.loc)

    def __str__(self) -> str:
        return f"{self.path}: {self.message}"


def format_path(loc: Iterable[str | int]) -> str:
    """``('obstacles', 2, 'radius')`` → ``obstacles[2].radius``; ``()`` → ``$``."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += f".{part}" if out else str(part)
    return out or "$"


def raise_faults(faults: Sequence[Fault], title: str = "Scenario") -> None:
    """Raise a ``ValidationError`` holding ``faults`` (no-op when empty)."""
    if not faults:
        return
    details: list[InitErrorDetails] = [
        {
            "type": PydanticCustomError(
                FAULT_TYPE, "{message}", {"message": f.message, "final": len(f.loc)}
            ),
            "loc": f.loc,
            "input": None,
        }
        for f in faults
    ]
    raise ValidationError.from_exception_data(title, details)


def merge_faults(first: Sequence[Fault], second: Sequence[Fault]) -> list[Fault]:
    """``first`` plus the faults of ``second`` not at or below a location of ``first``.

    Used to let a precise check (``expected 2 coordinates, got 3``) replace a
    generic pydantic message about the same value.
    """
    taken = {f.loc for f in first}

    def covered(loc: Loc) -> bool:  # O(depth): every prefix is one set look-up
        return any(loc[:n] in taken for n in range(len(loc) + 1))

    out = list(first)
    seen = set(first)
    for f in second:
        if not covered(f.loc) and f not in seen:
            out.append(f)
            seen.add(f)
    return out


def _strip_tags(loc: Sequence[str | int], data: Any) -> Loc:
    """Drop discriminated-union tags from a pydantic ``loc``, guided by the input.

    A tag is recognised as the value of the ``shape`` or ``kind`` key of the
    object being descended into (at most one tag per object).
    """
    out: list[str | int] = []
    node: Any = data
    tagged = False
    for part in loc:
        if (
            isinstance(node, Mapping)
            and not tagged
            and isinstance(part, str)
            and part in (node.get("shape"), node.get("kind"))
        ):
            tagged = True
            continue
        out.append(part)
        tagged = False
        if isinstance(node, Mapping):
            node = node.get(part)
        elif isinstance(node, list | tuple) and isinstance(part, int) and 0 <= part < len(node):
            node = node[part]
        else:
            node = None
    return tuple(out)


def _number(x: object) -> str:
    if isinstance(x, float) and x.is_integer():
        return str(int(x))
    return str(x).strip("'\"")


def _union_message(loc: Loc, err: Mapping[str, Any]) -> tuple[Loc, str]:
    ctx = err.get("ctx") or {}
    key = _number(ctx.get("discriminator", "kind"))
    parent = next((p for p in reversed(loc) if isinstance(p, str)), "")
    what = _UNION_NAMES.get(parent, key)
    if err["type"] == "union_tag_not_found":
        inp = err.get("input")
        if not isinstance(inp, Mapping):
            return loc, "must be an object"
        return (*loc, key), "required"
    expected = ", ".join(t.strip().strip("'") for t in str(ctx.get("expected_tags", "")).split(","))
    return (*loc, key), f"unknown {what} {ctx.get('tag')!r}; expected one of {expected}"


def _message(err: Mapping[str, Any]) -> str:
    """Pydantic's message for ``err`` in the checks' terse style."""
    kind = str(err["type"])
    ctx = err.get("ctx") or {}
    simple = {
        "missing": "required",
        "extra_forbidden": "unknown field",
        "finite_number": "must be a finite number",
        "float_type": "must be a number",
        "float_parsing": "must be a number",
        "int_type": "must be an integer",
        "int_parsing": "must be an integer",
        "int_from_float": "must be an integer",
        "string_type": "must be a string",
        "bool_type": "must be true or false",
        "bool_parsing": "must be true or false",
        "list_type": "must be an array",
        "tuple_type": "must be an array",
        "dict_type": "must be an object",
        "model_type": "must be an object",
        "model_attributes_type": "must be an object",
        "none_required": "must be null",
    }
    if kind == FAULT_TYPE:
        return str(err["msg"])
    typed = {"float_type": "a number", "int_type": "an integer", "bool_type": "true or false"}
    if kind in typed and "input" in err:
        return _not_a(typed[kind], err["input"])
    if kind in simple:
        return simple[kind]
    bounds = {
        "greater_than": (">", "gt"),
        "greater_than_equal": (">=", "ge"),
        "less_than": ("<", "lt"),
        "less_than_equal": ("<=", "le"),
    }
    if kind in bounds:
        op, key = bounds[kind]
        return f"must be {op} {_number(ctx.get(key))}"
    if kind == "literal_error":
        return f"must be {ctx.get('expected')} (got {_json_repr(err.get('input'))})"
    if kind == "too_short":
        return f"must have at least {ctx.get('min_length')} items (got {ctx.get('actual_length')})"
    if kind == "too_long":
        return f"must have at most {ctx.get('max_length')} items (got {ctx.get('actual_length')})"
    if kind == "string_too_short":
        n = ctx.get("min_length")
        return "must not be empty" if n == 1 else f"must have at least {n} characters"
    if kind == "string_too_long":
        n = len(err["input"]) if isinstance(err.get("input"), str) else "more"
        return f"must have at most {ctx.get('max_length')} characters (got {n})"
    if kind == "string_pattern_mismatch":
        if ctx.get("pattern") == ID_PATTERN:
            return "must be printable: no control characters, tabs or line breaks"
        return f"must match the pattern {ctx.get('pattern')} (got {_json_repr(err.get('input'))})"
    if kind == "value_error":
        return str(ctx.get("error", err["msg"]))
    msg = str(err["msg"])
    return msg.replace("Input should be", "must be", 1)


#: Longest excerpt of an input value quoted in a message.
_QUOTE = 40


def _json_repr(x: object) -> str:
    """``x`` as JSON would spell it, cut to about :data:`_QUOTE` characters."""
    if isinstance(x, str):
        text = repr(x if len(x) <= _QUOTE else x[:_QUOTE])
        return text if len(x) <= _QUOTE else f"{text[:-1]}…{text[-1]} ({len(x)} characters)"
    if x is None:
        return "null"
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, int) and abs(x) > 10**_QUOTE:
        return f"an integer of {len(str(abs(x)))} digits"
    if isinstance(x, Mapping):
        return "an object"
    if isinstance(x, list | tuple):
        return "an array"
    text = str(x)
    return text if len(text) <= _QUOTE else text[:_QUOTE] + "…"


def _not_a(what: str, value: object) -> str:
    """``must be a number, not the string '2.5'`` and the like."""
    if isinstance(value, bool):
        got = f"the boolean {_json_repr(value)}"
    elif isinstance(value, str):
        got = f"the string {_json_repr(value)}"
    elif value is None:
        got = "null"
    elif isinstance(value, Mapping | list | tuple):
        got = _json_repr(value)
    elif isinstance(value, int) and abs(value) > 10**_QUOTE:
        got = f"{_json_repr(value)} (too large for a number)"
    else:
        got = _json_repr(value)
    return f"must be {what}, not {got}"


def document_order(faults: Iterable[Fault], data: Any) -> list[Fault]:
    """``faults`` sorted in the order their locations appear in the document ``data``."""

    positions: dict[int, dict[Any, int]] = {}  # id(object) → key → its position

    def position(node: Mapping[Any, Any], part: str | int) -> int:
        index = positions.get(id(node))
        if index is None:
            index = positions[id(node)] = {k: i for i, k in enumerate(node)}
        return index.get(part, len(index))

    def key(fault: Fault) -> tuple[int, ...]:
        out: list[int] = []
        node: Any = data
        for part in fault.loc:
            if isinstance(node, Mapping):
                out.append(position(node, part))
                node = node.get(part)
            elif isinstance(node, list | tuple) and isinstance(part, int):
                out.append(part)
                node = node[part] if 0 <= part < len(node) else None
            else:
                out.append(0)
                node = None
        return tuple(out)

    return sorted(faults, key=key)


def faults_from_errors(errors: Iterable[Mapping[str, Any]], data: Any) -> list[Fault]:
    """Convert pydantic error dicts (``ValidationError.errors()``) for input ``data``."""
    errors = list(errors)
    parents = {tuple(e.get("loc", ()))[:-1] for e in errors}
    out: list[Fault] = []
    seen: set[Fault] = set()
    for err in errors:
        loc = tuple(err.get("loc", ()))
        if err["type"] in ("too_short", "too_long") and loc in parents:
            continue  # the length counts valid items only; the item's error says more
        ctx = err.get("ctx") or {}
        if err["type"] == FAULT_TYPE and ctx.get("final") == len(loc):  # a JSON path already
            fault = Fault(loc, str(err["msg"]))
            if fault not in seen:
                seen.add(fault)
                out.append(fault)
            continue
        # A converted fault's last ``final`` parts are a JSON path already; only the
        # prefix added by enclosing models may still hold union tags.
        final = int(ctx.get("final", 0)) if err["type"] == FAULT_TYPE else 0
        head, tail = loc[: len(loc) - final], loc[len(loc) - final :]
        loc = _strip_tags(head, data) + tail
        if err["type"] in ("union_tag_not_found", "union_tag_invalid"):
            loc, message = _union_message(loc, err)
        else:
            message = _message(err)
        fault = Fault(loc, message)
        if fault not in seen:
            seen.add(fault)
            out.append(fault)
    return out
