"""The limits of scenario format v1 and the constrained types that enforce them.

A scenario is a file a person writes by hand or a script generates; these
limits keep every command's work bounded and every number usable:

- numbers are JSON numbers: a string (``"2.5"``) or a boolean (``true``) where a
  number belongs is refused (an integer is accepted where a float is expected);
- ids are short printable names: 1 to :data:`MAX_ID_LENGTH` characters, no
  control characters or line breaks;
- coordinates (positions, centres, vertices, waypoints, bounds, velocities) and
  lengths (radii, sizes) are finite with magnitude at most :data:`MAX_COORD`;
- counts are bounded: :data:`MAX_OBSTACLES`, :data:`MAX_TARGETS`,
  :data:`MAX_ROBOTS`, :data:`MAX_POLYGON_VERTICES` per polygon and
  :data:`MAX_TOTAL_VERTICES` over all polygons, :data:`MAX_MOTION_POINTS` per
  motion.

:data:`LIMITS` lists them all (the README's table and the schema's description
are built from it).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Annotated

from pydantic import AfterValidator, Field
from pydantic_core import PydanticCustomError

__all__ = [
    "ID_PATTERN",
    "LIMITS",
    "MAX_COORD",
    "MAX_DESCRIPTION_LENGTH",
    "MAX_ID_LENGTH",
    "MAX_MOTION_POINTS",
    "MAX_OBSTACLES",
    "MAX_POLYGON_VERTICES",
    "MAX_ROBOTS",
    "MAX_TARGETS",
    "MAX_TITLE_LENGTH",
    "MAX_TOTAL_VERTICES",
    "Coord",
    "Coord2",
    "Coord3",
    "Coordinate",
    "Id",
    "PositiveLength",
]

#: Largest magnitude of a coordinate, velocity component or length (m, m/s).
MAX_COORD = 1e6
#: Longest id (obstacle, target, robot ids and the scenario ``name``).
MAX_ID_LENGTH = 64
#: Longest ``title``.
MAX_TITLE_LENGTH = 200
#: Longest ``description``.
MAX_DESCRIPTION_LENGTH = 100_000
#: Most obstacles in one scenario.
MAX_OBSTACLES = 10_000
#: Most targets in one scenario.
MAX_TARGETS = 1_000
#: Most robots in one scenario.
MAX_ROBOTS = 1_000
#: Most vertices of one polygon.
MAX_POLYGON_VERTICES = 1_000
#: Most polygon vertices in one scenario, all polygons together.
MAX_TOTAL_VERTICES = 100_000
#: Most waypoints or samples in one motion.
MAX_MOTION_POINTS = 10_000

#: Printable: no C0/C1 control characters (so no line breaks or tabs either).
ID_PATTERN = r"^[^\x00-\x1f\x7f-\x9f]+$"

#: Every limit, as (what, value) pairs, in the order the README lists them.
LIMITS: Mapping[str, float] = {
    "coordinate / velocity component / length magnitude (m, m/s)": MAX_COORD,
    "id length (characters)": MAX_ID_LENGTH,
    "title length (characters)": MAX_TITLE_LENGTH,
    "description length (characters)": MAX_DESCRIPTION_LENGTH,
    "obstacles": MAX_OBSTACLES,
    "targets": MAX_TARGETS,
    "robots": MAX_ROBOTS,
    "vertices per polygon": MAX_POLYGON_VERTICES,
    "polygon vertices in all": MAX_TOTAL_VERTICES,
    "points per motion (waypoints, samples)": MAX_MOTION_POINTS,
}


def _within(x: float) -> float:
    """Refuse a coordinate whose magnitude exceeds :data:`MAX_COORD`."""
    if abs(x) > MAX_COORD:
        raise PydanticCustomError(
            "scenario_magnitude",
            f"must be within ±{MAX_COORD:g} (got {x:.6g})",
        )
    return x


def _at_most(x: float) -> float:
    """Refuse a length above :data:`MAX_COORD`."""
    if x > MAX_COORD:
        raise PydanticCustomError(
            "scenario_magnitude",
            f"must be at most {MAX_COORD:g} (got {x:.6g})",
        )
    return x


#: One coordinate (m) or velocity component (m/s): finite, ``|x| ≤ MAX_COORD``.
Coordinate = Annotated[
    float,
    AfterValidator(_within),
    Field(json_schema_extra={"minimum": -MAX_COORD, "maximum": MAX_COORD}),
]
Coord = Annotated[
    tuple[Coordinate, ...],
    Field(min_length=2, max_length=3, description="A point or vector, `dimension` numbers (m)."),
]
Coord2 = Annotated[
    tuple[Coordinate, ...], Field(min_length=2, max_length=2, description="(x, y) (m).")
]
Coord3 = Annotated[
    tuple[Coordinate, ...], Field(min_length=3, max_length=3, description="(x, y, z) (m).")
]
#: A length (m): ``0 < x ≤ MAX_COORD``.
PositiveLength = Annotated[
    float,
    Field(gt=0, description="A length (m), > 0.", json_schema_extra={"maximum": MAX_COORD}),
    AfterValidator(_at_most),
]
#: An id: a short printable name, unique among its kind.
Id = Annotated[
    str,
    Field(
        min_length=1,
        max_length=MAX_ID_LENGTH,
        pattern=ID_PATTERN,
        description=(
            f"Identifier, unique among its kind: 1 to {MAX_ID_LENGTH} printable characters."
        ),
    ),
]
