"""The one switch between the compiled (numba) paths and the numpy reference.

numba is optional (``pip install "reactive-sandbox[fast]"``).  Every ``*_compiled``
module (and ``controllers/*/compiled.py``) builds its loops with :func:`kernel`,
and every caller chooses between them and the numpy code it replaces by
:func:`numba_enabled`, nowhere else.  Each compiled loop performs the numpy code's
floating-point operations in the same order, so both paths give the same numbers
to the last bit; the numpy path stays the reference in the tests and the fallback.

- :data:`AVAILABLE`: numba imported, unless ``REACTIVE_SANDBOX_NUMBA=0`` in the
  environment at import (fixed for the process).
- :func:`numba_enabled`: whether callers take the compiled paths now;
  :data:`AVAILABLE` unless a :func:`forced` block says otherwise.
- :func:`kernel`: a function compiled by numba (cached on disk), or the function
  itself without numba (the same code, run by Python: slow, same results).
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from typing import Any

__all__ = ["AVAILABLE", "ENV", "forced", "kernel", "numba_enabled"]

#: The environment variable that turns numba off when set to ``0``.
ENV = "REACTIVE_SANDBOX_NUMBA"


def _load_numba() -> Any:
    """The ``numba`` module, or ``None`` when disabled by :data:`ENV` or missing."""
    if os.environ.get(ENV, "1") == "0":
        return None
    try:
        import numba
    except ImportError:  # pragma: no cover - exercised when numba is absent
        return None
    return numba


_numba = _load_numba()

#: numba is there and not disabled by ``REACTIVE_SANDBOX_NUMBA=0``.
AVAILABLE: bool = _numba is not None
_enabled = AVAILABLE


def numba_enabled() -> bool:
    """Whether the compiled paths are taken (read at every call, see :func:`forced`)."""
    return _enabled


@contextlib.contextmanager
def forced(on: bool) -> Iterator[None]:
    """Within the block, take the compiled paths (``on``, when :data:`AVAILABLE`) or
    the numpy reference (``not on``).

    For tests and benchmarks comparing the two paths; the switch is process-wide
    (not per thread), and restored on exit.
    """
    global _enabled
    saved = _enabled
    _enabled = bool(on) and AVAILABLE
    try:
        yield
    finally:
        _enabled = saved


def kernel(fn: Any) -> Any:
    """``fn`` compiled by numba (cached on disk, no GIL, numpy's error model), or
    ``fn`` itself without numba."""
    if _numba is None:
        return fn
    return _numba.njit(cache=True, nogil=True, error_model="numpy")(fn)
