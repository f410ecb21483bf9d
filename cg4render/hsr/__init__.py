"""Hidden-surface removal: the registry of algorithms, each obeying hsr.contract.

`REGISTRY` maps a name (the value of `--hsr`) to an implementation: a module path,
imported on first use so that a render loads only the algorithm it runs, or an object
with `prepare` and `resolve_band`. `register` adds one; the CLI, `compare` and `check`
take their choices from `names()`.
"""

from __future__ import annotations

import importlib

from cg4render.hsr.contract import HsrAlgorithm, HsrContext

REGISTRY: dict = {
    "zbuffer": "cg4render.hsr.zbuffer",
    "painter": "cg4render.hsr.painter",
    "warnock": "cg4render.hsr.warnock",
    "abuffer": "cg4render.hsr.abuffer",
}

__all__ = ["REGISTRY", "HsrAlgorithm", "HsrContext", "algorithm", "available", "is_available",
           "names", "register"]


def register(name: str, implementation) -> None:
    """Make `implementation` (a module path, a module or an object) the algorithm `name`."""
    REGISTRY[name] = implementation


def names() -> list:
    """Every registered algorithm's name, in registration order."""
    return list(REGISTRY)


def available() -> list:
    """Names of the registered algorithms whose implementation can be loaded (each is
    imported: a render asks `is_available` of its one algorithm instead)."""
    return [name for name in REGISTRY if is_available(name)]


def is_available(name: str) -> bool:
    """Whether `name` is registered and its implementation can be loaded."""
    if name not in REGISTRY:
        return False
    try:
        algorithm(name)
    except ModuleNotFoundError:
        return False
    return True


def algorithm(name: str) -> HsrAlgorithm:
    """The implementation of `name`, imported if it is given by its module path."""
    implementation = REGISTRY[name]
    if isinstance(implementation, str):
        implementation = importlib.import_module(implementation)
    return implementation
