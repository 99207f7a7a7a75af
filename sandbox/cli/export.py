"""``reactive-sandbox export`` and ``reactive-sandbox gallery``.

``export SCENARIO --html OUT.html`` records the run into one self-contained HTML
replay (:mod:`sandbox.ui.replay`); ``gallery --out DIR`` does so for every
built-in scenario and writes an index page (:mod:`sandbox.ui.gallery`).  Each
subparser is built by one function (:func:`add_export_parser`,
:func:`add_gallery_parser`) so other export formats add their flag there and their
branch to :func:`cmd_export`.  Imports are lazy: building the parser imports
nothing beyond the standard library.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path
from typing import Any

from sandbox.cli.io import check_out
from sandbox.report.io import Progress, UsageError
from sandbox.sim.trace import write_atomic

__all__ = ["add_export_parser", "add_gallery_parser", "cmd_export", "cmd_gallery"]


def _positive(flag: str) -> Any:
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{flag} must be a number, got {text!r}") from None
        if not math.isfinite(value) or value <= 0:
            raise argparse.ArgumentTypeError(f"{flag} must be a finite number > 0, got {text}")
        return value

    return parse


def add_export_parser(sub: Any) -> argparse.ArgumentParser:
    """The ``export`` subcommand (``sub`` is the parser's subparsers action)."""
    from sandbox.cli.run import scenario_arg

    e = sub.add_parser(
        "export", help="export a run as an offline HTML replay, or the scene as IR-SIM YAML"
    )
    e.add_argument("scenario", type=scenario_arg, help="scenario JSON or built-in name")
    e.add_argument(
        "--html", metavar="OUT.html", help="write a self-contained HTML replay of the run"
    )
    e.add_argument("--irsim", metavar="OUT.yaml", help="IR-SIM world YAML (2-D scenarios)")
    e.add_argument("--controller", help="replace every robot's controller kind")
    e.add_argument("--duration", type=float, help="simulated seconds (overrides sim.duration)")
    e.add_argument(
        "--speed",
        type=_positive("--speed"),
        help="simulated seconds per second of playback (default: real time, or faster "
        "so that the replay lasts at most 60 s)",
    )
    e.add_argument(
        "--fps", type=_positive("--fps"), default=20.0, help="frames per second (default 20)"
    )
    e.set_defaults(func=cmd_export)
    return e


def add_gallery_parser(sub: Any) -> argparse.ArgumentParser:
    """The ``gallery`` subcommand."""
    g = sub.add_parser("gallery", help="HTML replays of every built-in scenario and an index")
    g.add_argument("--out", required=True, metavar="DIR", help="folder to write (created)")
    g.add_argument(
        "--duration",
        type=_positive("--duration"),
        help="at most this many simulated seconds per scenario (default: each one's own)",
    )
    g.add_argument(
        "--fps", type=_positive("--fps"), default=10.0, help="frames per second (default 10)"
    )
    g.add_argument(
        "--only", action="append", default=[], metavar="NAME",
        help="only the scenario file NAME (e.g. ch2_escape_2d); repeatable",
    )  # fmt: skip
    g.set_defaults(func=cmd_gallery)
    return g


def _loaded(args: argparse.Namespace) -> Any:
    """The scenario of ``args`` as the UI loads it, with ``--duration``/``--controller``."""
    from sandbox.cli.run import load_run
    from sandbox.session.loader import Loaded

    scenario, setup = load_run(args)
    path = Path(args.scenario)
    title = scenario.title or scenario.name
    return Loaded(path, scenario.name, title, scenario.description or "", setup)


def cmd_export(args: argparse.Namespace) -> int:
    """One output per flag given: ``--irsim`` (the scene), then ``--html`` (a run)."""
    if not (args.html or args.irsim):
        raise UsageError("export needs an output: --html OUT.html or --irsim OUT.yaml")
    out = check_out(args.html, (".html", ".htm"), "--html")
    if args.irsim:
        from sandbox.cli.irsim import export_irsim

        code = export_irsim(args)
        if out is None or code:
            return code
    assert out is not None
    loaded = _loaded(args)
    from sandbox.ui.replay import ReplayOptions, record_replay

    bar = Progress(f"export {loaded.name}")
    try:
        replay = record_replay(loaded, ReplayOptions(fps=args.fps, speed=args.speed), progress=bar)
    except ValueError as e:
        bar.close()
        raise UsageError(str(e)) from None
    bar.close()
    try:
        write_atomic(out, replay.html.encode("utf-8"))
    except OSError as e:
        raise UsageError(f"cannot write {out}: {e.strerror or e}") from None
    speed = "real time" if replay.speed == 1.0 else f"{replay.speed:g}× real time"
    reached = sum(replay.reached)
    print(
        f"{out}: {replay.size / 1e6:.2f} MB, {replay.frames} frames, "
        f"{replay.sim_time:.1f} s simulated in {replay.playback:.1f} s of playback ({speed}); "
        f"{reached} of {len(replay.reached)} robots reached their goal"
    )
    return 0


def cmd_gallery(args: argparse.Namespace) -> int:
    from sandbox.ui.gallery import build_gallery

    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out {out}: exists and is not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise UsageError(f"--out {out}: cannot create it: {e.strerror or e}") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise UsageError(f"--out {out}: not writable")
    entries = build_gallery(
        out, duration=args.duration, fps=args.fps, only=tuple(args.only), log=sys.stderr
    )
    failed = [e for e in entries if e.error is not None]
    print(f"{out / 'index.html'}: {len(entries) - len(failed)} replays, {len(failed)} failed")
    return 1 if failed else 0
