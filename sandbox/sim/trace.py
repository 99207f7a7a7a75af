"""Traces of a run (time, states, commands, telemetry) and the run summary.

Formats: ``.json`` (one object, telemetry included), ``.csv`` (one row per robot
per step: t, robot, position, velocity, command, stage, lyapunov) and ``.npz``
(arrays ``t (T,)``, ``position (T, n, dim)``, ``velocity``, ``lyapunov (T, n)``).

Every file is written atomically (:func:`atomic_output`): into a temporary file
in the destination's directory, then renamed over the destination, so a run
killed mid-write leaves the old file as it was (and at worst a stale
``.NAME.*.tmp`` beside it).  JSON is strict: non-finite numbers become ``null``.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any, cast

import numpy as np

from sandbox.core.robots.limits import LIMIT_NAMES
from sandbox.sim.engine import Simulation

__all__ = [
    "TRACE_FORMATS",
    "atomic_output",
    "strict_json",
    "summary",
    "trace_arrays",
    "write_atomic",
    "write_trace",
]

TRACE_FORMATS = (".json", ".csv", ".npz")


def _f(x: float) -> float | None:
    return None if not np.isfinite(x) else float(x)


def summary(sim: Simulation, wall_time_s: float, controller: str | None = None) -> dict[str, Any]:
    """The ``run --json`` summary (the README's command-line contract)."""
    dist = sim.distances_to_goal()
    reached = sim.reached()
    robots = []
    for i, r in enumerate(sim.setup.robots):
        robots.append(
            {
                "id": r.id,
                "controller": r.controller.kind,
                "reached_goal": bool(reached[i]),
                "time_to_goal": _f(sim.time_to_goal[i]),
                "final_distance": float(dist[i]),
                "collided": bool(sim.collided[i]),
                "collision_time": _f(sim.collision_time[i]),
                "collision_obstacle": sim.collision_obstacle[i],
                "min_clearance": _f(sim.min_clearance[i]),
                "path_length": float(sim.path_length[i]),
                "max_speed": float(sim.max_speed[i]),
                "max_accel": float(sim.max_accel[i]),
                "trapped_events": int(sim.trapped_events[i]),
                "dwell_time": float(sim.stats.dwell[i]),
                "max_turn_rate": _f(sim.stats.max_turn_rate[i]),
                "max_wheel_speed": _f(sim.stats.max_wheel_speed[i]),
                "limit_steps": {
                    name: int(sim.stats.limit_steps[i, k]) for k, name in enumerate(LIMIT_NAMES)
                },
            }
        )
    kinds = sorted({r.controller.kind for r in sim.setup.robots})
    return {
        "scenario": sim.setup.name,
        "controller": controller or (",".join(kinds) if kinds else None),
        "sim_time": round(sim.t, 9),
        "steps": sim.steps,
        "wall_time_s": round(wall_time_s, 4),
        "robots": robots,
    }


def _history(sim: Simulation) -> list[dict[str, Any]]:
    """The recorded rows (``t``, ``position``, ``velocity``, ``command``, ``telemetry``)."""
    return cast("list[dict[str, Any]]", sim.history)


def trace_arrays(sim: Simulation) -> dict[str, np.ndarray]:
    """The recorded history as arrays."""
    h = _history(sim)
    lyap = np.array(
        [
            [
                np.nan if tel is None or tel.get("lyapunov") is None else tel["lyapunov"]
                for tel in row["telemetry"]
            ]
            for row in h
        ],
        dtype=np.float64,
    )
    return {
        "t": np.array([row["t"] for row in h], dtype=np.float64),
        "position": np.array([row["position"] for row in h], dtype=np.float64),
        "velocity": np.array([row["velocity"] for row in h], dtype=np.float64),
        "lyapunov": lyap,
    }


@contextlib.contextmanager
def atomic_output(path: Path) -> Iterator[IO[bytes]]:
    """A binary file that replaces ``path`` only once it is completely written.

    The data goes to a temporary file in ``path``'s directory (same file system),
    which is flushed, ``fsync``-ed and renamed over ``path`` with ``os.replace``;
    on any exception it is removed and ``path`` is untouched.  The new file gets
    the old file's permissions, or the usual ``0o666 & ~umask``.
    """
    path = Path(path)
    directory = path.parent if str(path.parent) else Path(".")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=directory)
    try:
        with os.fdopen(fd, "wb") as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        try:
            mode = os.stat(path).st_mode & 0o7777
        except OSError:
            umask = os.umask(0)
            os.umask(umask)
            mode = 0o666 & ~umask
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def write_atomic(path: Path, data: bytes) -> None:
    """``data`` written to ``path`` through :func:`atomic_output`."""
    with atomic_output(path) as fh:
        fh.write(data)


def strict_json(doc: object, **kwargs: Any) -> str:
    """``json.dumps`` that never writes ``NaN``/``Infinity``: they become ``null``."""
    return json.dumps(_jsonable(doc), allow_nan=False, **kwargs)


def _jsonable(x: object) -> object:
    if isinstance(x, np.ndarray):
        return [_jsonable(v) for v in x.tolist()]
    if isinstance(x, float | np.floating):
        return float(x) if np.isfinite(x) else None
    if isinstance(x, np.integer | np.bool_):
        return x.item()
    if isinstance(x, list | tuple):
        return [_jsonable(v) for v in x]
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    return x


def write_trace(sim: Simulation, path: Path) -> None:
    """Write the trace in the format named by ``path``'s suffix, atomically."""
    suffix = path.suffix.lower()
    if suffix not in TRACE_FORMATS:
        raise ValueError(f"unknown trace format {suffix!r}; use one of {', '.join(TRACE_FORMATS)}")
    ids = [r.id for r in sim.setup.robots]
    with atomic_output(path) as fh:
        if suffix == ".npz":
            arrays = trace_arrays(sim)
            np.savez_compressed(fh, robots=np.array(ids), **arrays)  # type: ignore[arg-type]
        elif suffix == ".json":
            doc = {
                "scenario": sim.setup.name,
                "robots": ids,
                "dt": sim.setup.config.dt,
                "steps": _history(sim),
            }
            fh.write(strict_json(doc).encode())
        else:
            text = io.TextIOWrapper(fh, encoding="utf-8", newline="")
            try:
                _write_csv(sim, ids, text)
                text.flush()
            finally:
                text.detach()  # the binary file stays open for atomic_output to finish


def _write_csv(sim: Simulation, ids: list[str], fh: IO[str]) -> None:
    """One row per robot per step (see the module doc)."""
    dim = sim.setup.world.dim
    axes = "xyz"[:dim]
    w = csv.writer(fh)
    w.writerow(
        ["t", "robot"]
        + [f"q{a}" for a in axes]
        + [f"v{a}" for a in axes]
        + ["cmd0", "cmd1", "cmd2"][: max(dim, 2)]
        + ["stage", "lyapunov"]
    )
    for row in _history(sim):
        for i, rid in enumerate(ids):
            tel = row["telemetry"][i]
            cmd = row["command"][i]
            cmd_vals: list[object] = [] if cmd is None else [float(c) for c in cmd]
            cmd_vals += [""] * (max(dim, 2) - len(cmd_vals))
            w.writerow(
                [f"{row['t']:.6f}", rid]
                + [f"{c:.9g}" for c in row["position"][i]]
                + [f"{c:.9g}" for c in row["velocity"][i]]
                + cmd_vals
                + [
                    "" if tel is None else tel.get("stage") or "",
                    "" if tel is None or tel.get("lyapunov") is None else tel["lyapunov"],
                ]
            )
