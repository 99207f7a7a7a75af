"""The optional top-level ``view`` of a scenario: what the browser and the thumbnails
show first.

``{"center": [x, y(, z)], "width": w}``: the camera looks at ``center`` (the
scenario's ``dimension`` numbers) and shows ``w`` metres of the world across the
picture (the height follows from the picture's aspect ratio).  Absent, the view is
framed automatically on the robots, the obstacles and the targets' paths
(:mod:`sandbox.report.framing`).  The view changes nothing of a run.

The coordinate length against ``dimension`` is a document check
(:mod:`sandbox.scenario.checks`), like every other coordinate's.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from sandbox.scenario.limits import Coord, PositiveLength

__all__ = ["View", "view_of"]


class View(BaseModel):
    """The part of the world shown when the scenario opens (format v1, optional)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True, strict=True)

    center: Coord = Field(description="The point the view is centred on (m), `dimension` numbers.")
    width: PositiveLength = Field(
        description="The width of the world shown across the view (m), > 0; the height "
        "follows from the view's aspect ratio."
    )


def view_of(data: Mapping[str, Any] | None) -> View | None:
    """The ``view`` of a scenario's JSON ``data``; ``None`` when absent or not valid.

    For callers that hold a scenario's data rather than its :class:`Scenario` (the
    browser's loaded document): a scenario that validated has a valid view.
    """
    if not isinstance(data, Mapping):
        return None
    raw = data.get("view")
    if not isinstance(raw, Mapping):
        return None
    center = raw.get("center")
    try:  # strict models take tuples where JSON has arrays
        return View.model_validate({**raw, "center": tuple(center or ())})
    except (ValidationError, TypeError):
        return None
