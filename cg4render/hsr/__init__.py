"""Hidden-surface removal algorithms; each returns the same VisibilityBuffer per band.

An algorithm is a module with `prepare(screen, bands, stats) -> state` (whole-image work:
binning, sorting, splitting) and `resolve_band(state, band, perspective, stats)`; for scenes with transmitting
surfaces, `prepare_layers`, `layer_rows` and `resolve_layers` (see `hsr.layers`).
"""

from __future__ import annotations

import importlib

ALGORITHMS = {
    "zbuffer": "cg4render.hsr.zbuffer",
    "painter": "cg4render.hsr.painter",
    "warnock": "cg4render.hsr.warnock",
    "abuffer": "cg4render.hsr.abuffer",
}


def available() -> list:
    """Names of the algorithms whose module is present."""
    names = []
    for name, module in ALGORITHMS.items():
        try:
            importlib.import_module(module)
        except ModuleNotFoundError:
            continue
        names.append(name)
    return names


def algorithm(name: str):
    """The module implementing `name`."""
    return importlib.import_module(ALGORITHMS[name])
