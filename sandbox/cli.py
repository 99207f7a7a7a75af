"""The ``reactive-sandbox`` command line (CONTRACTS.md).

Exit codes: 0 success; 1 the run finished but failed its goal (``run --check``);
2 bad input, with a message on stderr and never a traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import socket
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

__all__ = ["main"]


class UsageError(Exception):
    """Bad input on the command line; exit code 2."""


def _load(path: str):
    from sandbox.scenario import load_scenario

    return load_scenario(Path(path))


def _progress_bar(label: str) -> Callable[[float], None]:
    """A one-line progress bar on stderr when it is a terminal."""
    tty = sys.stderr.isatty()

    def update(fraction: float) -> None:
        if not tty:
            return
        width = 30
        filled = int(width * fraction)
        sys.stderr.write(f"\r{label} [{'#' * filled}{'.' * (width - filled)}] {fraction:4.0%}")
        if fraction >= 1.0:
            sys.stderr.write("\n")
        sys.stderr.flush()

    return update


def _check_duration(duration: float | None, dt: float) -> None:
    """``--duration`` must be finite, > 0 and give at most 10⁷ steps of ``dt``."""
    from sandbox.scenario import MAX_STEPS

    if duration is None:
        return
    if not math.isfinite(duration) or duration <= 0:
        raise UsageError("--duration must be a finite number > 0")
    if duration / dt > MAX_STEPS:
        raise UsageError(
            f"--duration {duration:g} s with dt = {dt:g} s gives more than {MAX_STEPS:.0e} steps"
        )


def _check_writable(path: Path) -> None:
    """Refuse an output path that cannot be written, before any work is done."""
    if path.is_dir():
        raise UsageError(f"cannot write {path}: it is a directory")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise UsageError(f"cannot write {path}: no directory {parent}")
    if not os.access(parent, os.W_OK):
        raise UsageError(f"cannot write {path}: {parent} is not writable")


def _port(text: str) -> int:
    try:
        port = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a port number: {text!r}") from None
    if not 0 <= port <= 65535:
        raise argparse.ArgumentTypeError(f"port must be in 0..65535, got {port}")
    return port


def _check_host(host: str) -> None:
    """The address must be one this machine can bind."""
    try:
        infos = socket.getaddrinfo(host, None, type=socket.SOCK_STREAM)
    except (socket.gaierror, UnicodeError) as e:
        raise UsageError(f"--host {host!r} is not an address: {e}") from None
    family, _, _, _, sockaddr = infos[0]
    with socket.socket(family, socket.SOCK_STREAM) as sock:
        try:
            sock.bind((sockaddr[0], 0))
        except OSError as e:
            raise UsageError(f"--host {host!r} cannot be bound here: {e.strerror or e}") from None


def cmd_validate(args: argparse.Namespace) -> int:
    from sandbox.scenario import ScenarioError

    bad = 0
    for path in args.scenarios:
        try:
            _load(path)
        except ScenarioError as e:
            bad += 1
            for fault in e.faults:
                print(f"{path}: {fault}", file=sys.stderr)
        else:
            print(f"{path}: ok")
    return 2 if bad else 0


def cmd_schema(args: argparse.Namespace) -> int:
    from sandbox.scenario import scenario_schema

    print(json.dumps(scenario_schema(), indent=2))
    return 0


def cmd_list(args: argparse.Namespace) -> int:
    from sandbox.core.controllers import CONTROLLERS
    from sandbox.core.models import MODELS
    from sandbox.scenario import ScenarioError
    from sandbox.scenario.catalog import scenario_files

    scenarios = []
    for path in scenario_files():
        try:
            sc = _load(str(path))
            scenarios.append({"file": path.name, "name": sc.name, "title": sc.title})
        except ScenarioError as e:
            scenarios.append({"file": path.name, "error": e.faults[0] if e.faults else "invalid"})
    controllers = [
        {"kind": c.kind, "title": c.title, "chapter": c.chapter, "output": c.output}
        for c in CONTROLLERS.values()
    ]
    models = [{"kind": m.kind, "title": m.title} for m in MODELS.values()]
    if args.json:
        print(json.dumps({"scenarios": scenarios, "controllers": controllers, "models": models}))
        return 0
    print("Scenarios:")
    for s in scenarios:
        print(f"  {s['file']:<34} {s.get('title') or s.get('error', '')}")
    print("Controllers:")
    for c in controllers:
        print(f"  {c['kind']:<14} {c['title']}  [{c['chapter']}]")
    print("Robot models:")
    for m in models:
        print(f"  {m['kind']:<20} {m['title']}")
    return 0


def cmd_run(args: argparse.Namespace) -> int:
    from sandbox.sim.engine import Simulation, SimulationError
    from sandbox.sim.setup import setup_from_scenario, with_controller
    from sandbox.sim.trace import TRACE_FORMATS, summary, write_trace

    out = Path(args.out) if args.out else None
    if out is not None:
        if out.suffix.lower() not in TRACE_FORMATS:
            raise UsageError(f"--out must end in one of {', '.join(TRACE_FORMATS)}")
        _check_writable(out)
    scenario = _load(args.scenario)
    _check_duration(args.duration, scenario.sim.dt)
    setup = setup_from_scenario(scenario, duration=args.duration)
    if args.controller:
        try:
            setup = with_controller(setup, args.controller)
        except (KeyError, ValueError) as e:
            raise UsageError(str(e).strip("'\"")) from None
    start = time.perf_counter()
    sim = Simulation(setup, record=out is not None)
    try:
        sim.run(progress=None if args.json else _progress_bar(f"run {setup.name}"))
    except SimulationError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    wall = time.perf_counter() - start
    result = summary(sim, wall, args.controller)
    if out is not None:
        try:
            write_trace(sim, out)
        except OSError as e:
            raise UsageError(f"cannot write {out}: {e.strerror or e}") from None
    if args.json:
        print(json.dumps(result))
    else:
        print(f"{result['scenario']}: {result['sim_time']:.2f} s simulated in {wall:.2f} s")
        for r in result["robots"]:
            status = (
                "collided"
                if r["collided"]
                else ("reached goal" if r["reached_goal"] else "did not reach goal")
            )
            print(
                f"  {r['id']}: {status}; final distance {r['final_distance']:.3f} m, "
                f"path {r['path_length']:.1f} m, max speed {r['max_speed']:.2f} m/s, "
                f"trapped {r['trapped_events']}×"
            )
    if args.check and not all(r["reached_goal"] for r in result["robots"]):
        return 1
    return 0


def cmd_serve(args: argparse.Namespace) -> int:
    _check_host(args.host)
    from sandbox.ui.app import serve

    return serve(args.scenario, host=args.host, port=args.port)


def cmd_analyze(args: argparse.Namespace) -> int:
    from sandbox.cli_analysis import analyze

    return analyze(args)


def cmd_basin(args: argparse.Namespace) -> int:
    from sandbox.cli_analysis import basin

    return basin(args)


def cmd_bench(args: argparse.Namespace) -> int:
    from sandbox.bench import bench

    return bench(args)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="reactive-sandbox",
        description="Reactive Control Sandbox: the controllers of 'Reactive Control of "
        "Autonomous Dynamical Systems' (2010), in the browser and headless.",
    )
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    s = sub.add_parser("serve", help="the sandbox in the browser")
    s.add_argument("scenario", nargs="?", help="scenario JSON (default: the embedded one)")
    s.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1)")
    s.add_argument("--port", type=_port, default=8080, help="port (default 8080)")
    s.set_defaults(func=cmd_serve)

    r = sub.add_parser("run", help="run a scenario headless")
    r.add_argument("scenario")
    r.add_argument("--controller", help="replace every robot's controller kind")
    r.add_argument("--duration", type=float, help="simulated seconds (overrides sim.duration)")
    r.add_argument("--out", help="write the trace: TRACE.json, TRACE.csv or TRACE.npz")
    r.add_argument("--json", action="store_true", help="print the summary as JSON")
    r.add_argument(
        "--check", action="store_true", help="exit 1 unless every robot reached its goal"
    )
    r.set_defaults(func=cmd_run)

    v = sub.add_parser("validate", help="check scenario files")
    v.add_argument("scenarios", nargs="+")
    v.set_defaults(func=cmd_validate)

    sc = sub.add_parser("schema", help="print the JSON Schema of the scenario format")
    sc.set_defaults(func=cmd_schema)

    a = sub.add_parser(
        "analyze", help="stationary points, region of attraction, theorem conditions"
    )
    a.add_argument("scenario")
    a.add_argument("--robot", help="robot id (default: the first)")
    a.add_argument("--json", action="store_true")
    a.set_defaults(func=cmd_analyze)

    bs = sub.add_parser("basin", help="basin map: the outcome of a grid of start points")
    bs.add_argument("scenario")
    bs.add_argument("--controller", help="controller kind (default: the robot's)")
    bs.add_argument("--robot", help="robot id (default: the first)")
    bs.add_argument("--grid", type=int, default=64, help="grid points per axis (default 64)")
    bs.add_argument("--duration", type=float, help="simulated seconds per start")
    bs.add_argument("--out", required=True, help="FILE.png or FILE.json")
    bs.set_defaults(func=cmd_basin)

    li = sub.add_parser("list", help="built-in scenarios and controllers")
    li.add_argument("--json", action="store_true")
    li.set_defaults(func=cmd_list)

    b = sub.add_parser("bench", help="measure throughput (robot-steps per second)")
    b.add_argument("--quick", action="store_true", help="fewer repetitions")
    b.add_argument("--json", action="store_true")
    b.set_defaults(func=cmd_bench)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    from sandbox.scenario import ScenarioError

    try:
        return int(args.func(args))
    except ScenarioError as e:
        for fault in e.faults:
            print(f"{getattr(args, 'scenario', '')}: {fault}", file=sys.stderr)
        return 2
    except UsageError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
