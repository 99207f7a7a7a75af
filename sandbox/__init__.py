"""Reactive Control Sandbox: the thesis's reactive controllers, live in a browser.

The Python API (imported on first use, so ``import sandbox`` is cheap and
``import sandbox.core.geometry`` pulls in neither the simulation nor viser):

- :func:`load_scenario`: a validated scenario from a file, a built-in name or a dict;
- :func:`simulate`: a run to the end, with its ``run --json`` summary;
- :func:`analyze`: ``analyze --json`` (stationary points, Pc and M, conditions);
- :func:`basin`: a basin map over a grid of starts;
- :func:`serve`: the browser sandbox in the background, with a handle.

See :mod:`sandbox.api`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from sandbox.api import Run, analyze, basin, load_scenario, serve, simulate

__all__ = ["Run", "analyze", "basin", "load_scenario", "serve", "simulate"]


def __getattr__(name: str) -> Any:
    if name in __all__:
        from sandbox import api

        value = getattr(api, name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'sandbox' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *__all__])
