"""The longest shipped runs, simulated on the machine's second core meanwhile.

``pytest`` runs on one core; the CI machine has two.  The Ch. 2, 4 and 5 runs to
the end (:data:`LONG`, about 125,000 steps) are what the session's tests wait for
longest, so when the collected tests read them (:data:`READERS`), a forked process
simulates them, in the order they are read, while the other headless modules run
(the modules that read them run last of those: tests/conftest.py).  The child is
the same process image with the same compiled code, so its numbers are the very
same: it sends each finished :class:`~tests.runs.ScenarioRun` back (the
simulation's state without its setup, which the parent rebuilds from the same
file), and the parent takes it when a test first asks.  Each process claims a run
before it begins it: a run the child has not begun when a test asks, the parent
simulates itself, and so it does without the child (``RUNS_IN_BACKGROUND=0``, one
core) or when the child failed.  The browser modules come after the readers, and
the first of them stops the child: it never runs beside Chromium.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import pickle
import shutil
import tempfile
import time
from pathlib import Path
from typing import Any

from tests.runs import ScenarioRun, new_run

#: The runs handed to the child, in the order the reading modules first ask for them.
LONG = (
    "ch2_escape_2d",
    "ch2_escape_3d",
    "ch2_example1_saddle",
    "ch2_example2_local_min",
    "ch2_experiment_unicycle",
    "ch4_fig4_7_static",
    "ch4_fig4_8_moving",
    "ch5_fig5_5_detour",
    "ch5_fig5_6_sine_target",
    "ch5_fig5_7_moving_obstacles",
)
#: The modules that read them (through the ``runs`` fixture).
READERS = frozenset(
    {
        "test_ch2_scenarios.py",
        "test_ch4_ch5_runs.py",
        "test_polar.py",
        "test_regression.py",
        "test_tracking.py",
    }
)


def enabled() -> bool:
    """A second core, and not switched off by ``RUNS_IN_BACKGROUND=0``."""
    return os.environ.get("RUNS_IN_BACKGROUND", "1") != "0" and (os.cpu_count() or 1) >= 2


def _state(run: ScenarioRun) -> dict[str, Any]:
    sim = {k: v for k, v in vars(run.sim).items() if k not in ("setup", "groups")}
    return {"sim": sim, "rows": run.rows, "trace": run.trace, "stats_at": run.stats_at}


def _claim(folder: str, name: str) -> bool:
    """True for the first of the two processes to claim ``name`` (it simulates it)."""
    try:
        os.close(os.open(Path(folder) / f"{name}.claim", os.O_CREAT | os.O_EXCL | os.O_WRONLY))
    except FileExistsError:
        return False
    return True


def _work(names: tuple[str, ...], folder: str) -> None:
    """The child: each run it claims to its end, written to ``folder/<name>.pkl``."""
    for name in names:
        if not _claim(folder, name):
            continue  # the parent asked first: it simulates this one itself
        run = new_run(name)
        run.finish()
        tmp = Path(folder) / f"{name}.tmp"
        tmp.write_bytes(pickle.dumps(_state(run), protocol=pickle.HIGHEST_PROTOCOL))
        os.replace(tmp, Path(folder) / f"{name}.pkl")


class Background:
    """The child simulating ``names``; :meth:`take` waits for one of them."""

    def __init__(self, names: tuple[str, ...]) -> None:
        self.names = names
        self.folder = tempfile.mkdtemp(prefix="sandbox-runs-")
        ctx = multiprocessing.get_context("fork")
        self.proc = ctx.Process(target=_work, args=(names, self.folder), daemon=True)
        self.proc.start()

    def take(self, name: str) -> ScenarioRun | None:
        """The child's finished run of ``name``; None if the caller is to simulate it:
        not the child's, not yet begun by it (the caller claims it), or the child failed."""
        if name not in self.names or _claim(self.folder, name):
            return None
        path = Path(self.folder) / f"{name}.pkl"
        while not path.exists():
            if not self.proc.is_alive() and not path.exists():
                return None
            time.sleep(0.05)
        state = pickle.loads(path.read_bytes())
        path.unlink()
        run = new_run(name, advance=False)
        vars(run.sim).update(state["sim"])
        run.rows, run.trace, run.stats_at = state["rows"], state["trace"], state["stats_at"]
        return run

    def stop(self) -> None:
        if self.proc.is_alive():
            self.proc.terminate()
        self.proc.join(10)
        with contextlib.suppress(OSError):
            shutil.rmtree(self.folder)


#: The session's child, if any (started by tests/conftest.py after collection).
CURRENT: Background | None = None
