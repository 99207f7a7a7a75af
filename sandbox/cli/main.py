"""The ``reactive-sandbox`` command line (the public contract of the README).

Exit codes: 0 success; 1 the run finished but failed its goal (``run --check``)
or went non-finite (the message names the robot and the time); 2 bad input, with
a message on stderr naming the JSON path, gain or flag, and never a traceback.

Imports are lazy per command: ``validate``, ``run``, ``list`` and ``schema``
never import viser (``serve`` does) nor the analysis (``analyze``, ``basin``).
A closed stdout (``schema | head``) ends the command quietly.

A ``SCENARIO`` argument is a file or a built-in scenario's name (``run
ch2_escape_2d`` from any folder; :func:`sandbox.scenario.catalog.resolve_scenario`).
``export SCENARIO`` (:mod:`sandbox.cli.export`) takes one optional flag per output
format: ``--html OUT.html`` (a replay, :mod:`sandbox.ui.replay`) and ``--irsim
OUT.yaml`` (:mod:`sandbox.cli.irsim`, which also reads ``import-irsim IN.yaml``).
"""

from __future__ import annotations

import argparse
import sys
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from sandbox.cli.export import add_export_parser, add_gallery_parser
from sandbox.cli.io import silence_stdout
from sandbox.cli.run import cmd_run, load_file, not_found_hint, scenario_arg
from sandbox.report.io import UsageError, describe, strict_dumps

__all__ = ["UsageError", "main"]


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
    import socket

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
            load_file(path)
        except ScenarioError as e:
            bad += 1
            for fault in not_found_hint(e.faults):
                print(f"{path}: {fault}", file=sys.stderr)
        else:
            print(f"{path}: ok")
    return 2 if bad else 0


def cmd_schema(args: argparse.Namespace) -> int:
    from sandbox.scenario import scenario_schema

    print(strict_dumps(scenario_schema(), indent=2))
    return 0


def cmd_list(args: argparse.Namespace) -> int:
    from sandbox.cli.listing import list_command

    return list_command(args)


def cmd_serve(args: argparse.Namespace) -> int:
    if args.scenario is not None and not Path(args.scenario).exists():
        from sandbox.scenario import ScenarioError

        raise ScenarioError(["file not found"], args.scenario)  # before viser loads
    _check_host(args.host)
    from sandbox.ui.app import serve

    return serve(
        args.scenario,
        host=args.host,
        port=args.port,
        allow_origins=tuple(args.allow_origin),
        workdir=args.workdir,
    )


def cmd_analyze(args: argparse.Namespace) -> int:
    from sandbox.cli.analyze import analyze

    return analyze(args)


def cmd_basin(args: argparse.Namespace) -> int:
    from sandbox.cli.basin import basin

    return basin(args)


def cmd_import_irsim(args: argparse.Namespace) -> int:
    from sandbox.cli.irsim import import_irsim

    return import_irsim(args)


def _add_import_parser(sub: Any) -> None:
    """``import-irsim IN.yaml``; ``export`` (with ``--irsim``) is
    :func:`sandbox.cli.export.add_export_parser`."""
    i = sub.add_parser("import-irsim", help="read an IR-SIM world YAML as a scenario")
    i.add_argument("yaml", metavar="IN.yaml", help="IR-SIM world YAML")
    i.add_argument("--out", metavar="OUT.json", help="write the scenario here (default: stdout)")
    i.set_defaults(func=cmd_import_irsim)


def cmd_bench(args: argparse.Namespace) -> int:
    from sandbox.cli.bench import bench

    return bench(args)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="reactive-sandbox",
        description="Reactive Control Sandbox: the controllers of 'Reactive Control of "
        "Autonomous Dynamical Systems' (2010), in the browser and headless.",
    )
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    s = sub.add_parser("serve", help="the sandbox in the browser")
    s.add_argument(
        "scenario",
        nargs="?",
        type=scenario_arg,
        help="scenario JSON or built-in name (default: the embedded one)",
    )
    s.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1)")
    s.add_argument("--port", type=_port, default=8080, help="port (default 8080)")
    s.add_argument(
        "--allow-origin",
        action="append",
        default=[],
        metavar="ORIGIN",
        help="also accept the websocket from this page origin (scheme://host[:port]), "
        "for deliberate embedding; repeatable",
    )
    s.add_argument(
        "--workdir",
        default="my-scenarios",
        metavar="DIR",
        help="folder the browser's Save writes scenarios to, listed in its dropdown "
        "(default ./my-scenarios, created on the first save)",
    )
    s.set_defaults(func=cmd_serve)

    r = sub.add_parser("run", help="run a scenario headless")
    r.add_argument("scenario", type=scenario_arg, help="scenario JSON or built-in name")
    r.add_argument("--controller", help="replace every robot's controller kind")
    r.add_argument("--duration", type=float, help="simulated seconds (overrides sim.duration)")
    r.add_argument("--out", help="write the trace: TRACE.json, TRACE.csv or TRACE.npz")
    r.add_argument("--json", action="store_true", help="print the summary as JSON")
    r.add_argument(
        "--check", action="store_true", help="exit 1 unless every robot reached its goal"
    )
    r.set_defaults(func=cmd_run)

    v = sub.add_parser("validate", help="check scenario files")
    v.add_argument("scenarios", nargs="+", help="scenario JSON files or built-in names")
    v.set_defaults(func=cmd_validate)

    sc = sub.add_parser("schema", help="print the JSON Schema of the scenario format")
    sc.set_defaults(func=cmd_schema)

    a = sub.add_parser(
        "analyze", help="stationary points, region of attraction, theorem conditions"
    )
    a.add_argument("scenario", type=scenario_arg, help="scenario JSON or built-in name")
    a.add_argument("--robot", help="robot id (default: the first)")
    a.add_argument("--json", action="store_true")
    a.set_defaults(func=cmd_analyze)

    bs = sub.add_parser("basin", help="basin map: the outcome of a grid of start points")
    bs.add_argument("scenario", type=scenario_arg, help="scenario JSON or built-in name")
    bs.add_argument("--controller", help="controller kind (default: the robot's)")
    bs.add_argument("--robot", help="robot id (default: the first)")
    bs.add_argument("--grid", type=int, default=64, help="grid points per axis (default 64)")
    bs.add_argument("--duration", type=float, help="simulated seconds per start")
    bs.add_argument("--out", required=True, help="FILE.png or FILE.json")
    bs.set_defaults(func=cmd_basin)

    li = sub.add_parser("list", help="built-in scenarios and controllers")
    li.add_argument("--json", action="store_true")
    li.set_defaults(func=cmd_list)

    _add_import_parser(sub)

    b = sub.add_parser("bench", help="measure throughput (robot-steps per second)")
    b.add_argument("--quick", action="store_true", help="fewer repetitions")
    b.add_argument("--json", action="store_true")
    b.set_defaults(func=cmd_bench)

    add_export_parser(sub)
    add_gallery_parser(sub)
    return p


def _run(args: argparse.Namespace) -> int:
    """Run the command; every failure becomes a message and an exit code."""
    from sandbox.scenario import ScenarioError

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # overflow noise from numpy
            code = int(args.func(args))
        sys.stdout.flush()
        return code
    except ScenarioError as e:
        for fault in not_found_hint(e.faults):
            print(f"{getattr(args, 'scenario', '')}: {fault}", file=sys.stderr)
        return 2
    except UsageError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except MemoryError:
        print(f"error: {args.command}: not enough memory for this scenario", file=sys.stderr)
        return 2
    except RecursionError as e:
        print(f"error: {args.command}: the input is nested too deeply ({e})", file=sys.stderr)
        return 2


def main(argv: Sequence[str] | None = None) -> int:
    """``reactive-sandbox ARGS``; returns the exit code (never raises for bad input)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return _run(args)
    except BrokenPipeError:  # the reader went away (``schema | head``): stop quietly
        silence_stdout()
        return 0
    except KeyboardInterrupt:
        return 130
    except Exception as e:  # a bug: say where, in one line, and ask for a report
        print(
            f"error: internal error in {args.command}: {describe(e)}; please report it "
            "with the scenario",
            file=sys.stderr,
        )
        return 1


if __name__ == "__main__":
    sys.exit(main())
