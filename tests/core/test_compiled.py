"""The one compiled switch, :mod:`sandbox.core.compiled`.

- :func:`~sandbox.core.compiled.forced` flips every compiled path at once and restores it;
- ``REACTIVE_SANDBOX_NUMBA=0`` turns numba off for the process (kernels stay Python);
- no other module of the package imports numba or reads that variable, and every
  ``*_compiled`` module builds its kernels with :func:`~sandbox.core.compiled.kernel`.
"""

from __future__ import annotations

import ast
import os
import subprocess
import sys
from pathlib import Path

import pytest

from sandbox.core import compiled

ROOT = Path(__file__).resolve().parents[2]
SANDBOX = ROOT / "sandbox"
SWITCH = SANDBOX / "core" / "compiled.py"


def test_forced_switches_and_restores() -> None:
    start = compiled.numba_enabled()
    assert start == compiled.AVAILABLE
    with compiled.forced(False):
        assert not compiled.numba_enabled()
        with compiled.forced(True):
            assert compiled.numba_enabled() == compiled.AVAILABLE
        assert not compiled.numba_enabled()
    assert compiled.numba_enabled() == start
    with pytest.raises(RuntimeError), compiled.forced(False):
        raise RuntimeError
    assert compiled.numba_enabled() == start


def test_environment_turns_numba_off() -> None:
    code = (
        "from sandbox.core import compiled\n"
        "from sandbox.core.geometry import packed_compiled\n"
        "assert not compiled.AVAILABLE and not compiled.numba_enabled()\n"
        "assert not hasattr(packed_compiled.balls, 'py_func')  # plain Python\n"
    )
    env = dict(os.environ, PYTHONPATH=str(ROOT), **{compiled.ENV: "0"})
    subprocess.run([sys.executable, "-c", code], check=True, env=env, cwd=ROOT, timeout=120)


def _modules() -> list[tuple[Path, ast.Module]]:
    return [(p, ast.parse(p.read_text(), filename=str(p))) for p in sorted(SANDBOX.rglob("*.py"))]


def test_only_the_switch_imports_numba_or_reads_its_variable() -> None:
    offenders = []
    for path, tree in _modules():
        if path == SWITCH:
            continue
        for node in ast.walk(tree):
            names: list[str] = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module or ""]
            if any(n == "numba" or n.startswith("numba.") for n in names):
                offenders.append(f"{path.relative_to(ROOT)}:{node.lineno} imports numba")
            if isinstance(node, ast.Constant) and node.value == compiled.ENV:
                offenders.append(f"{path.relative_to(ROOT)}:{node.lineno} reads {compiled.ENV}")
    assert not offenders, offenders


def test_compiled_modules_take_their_kernel_from_the_switch() -> None:
    """Every ``*_compiled`` module and ``controllers/*/compiled.py`` uses the one ``kernel``."""
    paths = [p for p, _ in _modules() if p.stem.endswith("_compiled") or p.stem == "compiled"]
    assert len(paths) >= 9
    missing = []
    for path in paths:
        if path == SWITCH:
            continue
        tree = ast.parse(path.read_text())
        if not any(
            isinstance(n, ast.ImportFrom)
            and n.module == "sandbox.core.compiled"
            and any(a.name == "kernel" for a in n.names)
            for n in ast.walk(tree)
        ):
            missing.append(str(path.relative_to(ROOT)))
    assert not missing, missing
