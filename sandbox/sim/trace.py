"""Traces of a run (time, states, commands, telemetry) and the run summary.

Formats: ``.json`` (one object, telemetry included), ``.csv`` (one row per robot
per step: t, robot, position, velocity, command, stage, lyapunov) and ``.npz``
(arrays ``t (T,)``, ``position (T, n, dim)``, ``velocity``, ``lyapunov (T, n)``).
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

import numpy as np

from sandbox.sim.engine import Simulation

__all__ = ["TRACE_FORMATS", "summary", "trace_arrays", "write_trace"]

TRACE_FORMATS = (".json", ".csv", ".npz")


def _f(x: float) -> float | None:
    return None if not np.isfinite(x) else float(x)


def summary(sim: Simulation, wall_time_s: float, controller: str | None = None) -> dict[str, Any]:
    """The ``run --json`` object of CONTRACTS.md."""
    tol = sim.setup.config.goal_tolerance
    dist = sim.distances_to_goal()
    robots = []
    for i, r in enumerate(sim.setup.robots):
        robots.append(
            {
                "id": r.id,
                "controller": r.controller.kind,
                "reached_goal": bool(dist[i] <= tol and not sim.collided[i]),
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


def trace_arrays(sim: Simulation) -> dict[str, np.ndarray]:
    """The recorded history as arrays."""
    h = sim.history
    lyap = np.array(
        [
            [
                np.nan if tel is None or tel.get("lyapunov") is None else tel["lyapunov"]
                for tel in row["telemetry"]
            ]  # type: ignore[union-attr]
            for row in h
        ],
        dtype=float,
    )
    return {
        "t": np.array([row["t"] for row in h], dtype=float),
        "position": np.array([row["position"] for row in h], dtype=float),
        "velocity": np.array([row["velocity"] for row in h], dtype=float),
        "lyapunov": lyap,
    }


def _jsonable(x: object) -> object:
    if isinstance(x, np.ndarray):
        return [_jsonable(v) for v in x.tolist()]
    if isinstance(x, float):
        return x if np.isfinite(x) else None
    if isinstance(x, list | tuple):
        return [_jsonable(v) for v in x]
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    return x


def write_trace(sim: Simulation, path: Path) -> None:
    """Write the trace in the format named by ``path``'s suffix."""
    suffix = path.suffix.lower()
    ids = [r.id for r in sim.setup.robots]
    if suffix == ".npz":
        arrays = trace_arrays(sim)
        np.savez_compressed(path, robots=np.array(ids), **arrays)  # type: ignore[arg-type]
    elif suffix == ".json":
        doc = {
            "scenario": sim.setup.name,
            "robots": ids,
            "dt": sim.setup.config.dt,
            "steps": [_jsonable(row) for row in sim.history],
        }
        path.write_text(json.dumps(doc))
    elif suffix == ".csv":
        dim = sim.setup.world.dim
        axes = "xyz"[:dim]
        with path.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(
                ["t", "robot"]
                + [f"q{a}" for a in axes]
                + [f"v{a}" for a in axes]
                + ["cmd0", "cmd1", "cmd2"][: max(dim, 2)]
                + ["stage", "lyapunov"]
            )
            for row in sim.history:
                for i, rid in enumerate(ids):
                    tel = row["telemetry"][i]  # type: ignore[index]
                    cmd = row["command"][i]  # type: ignore[index]
                    cmd_vals: list[object] = [] if cmd is None else [float(c) for c in cmd]
                    cmd_vals += [""] * (max(dim, 2) - len(cmd_vals))
                    w.writerow(
                        [f"{row['t']:.6f}", rid]
                        + [f"{c:.9g}" for c in row["position"][i]]  # type: ignore[index]
                        + [f"{c:.9g}" for c in row["velocity"][i]]  # type: ignore[index]
                        + cmd_vals
                        + [
                            "" if tel is None else tel.get("stage") or "",
                            "" if tel is None or tel.get("lyapunov") is None else tel["lyapunov"],
                        ]
                    )
    else:
        raise ValueError(f"unknown trace format {suffix!r}; use one of {', '.join(TRACE_FORMATS)}")
