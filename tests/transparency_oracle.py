"""A brute-force HSR oracle for transmitting scenes, registered as a test algorithm.

It collects every fragment of every pixel from the scanline core (all triangles over the
whole row slice, no binning, no depth buffer), then sorts each pixel's fragments with
Python's own sort by (nearer first, lowest index) and cuts each list after its first
opaque surface, one pixel at a time. Slow, simple, and independent of the four
algorithms' ordering code.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np

from cg4render.hsr.layers import layers_of
from cg4render.pipeline.raster import edge_table, rasterize_band


class State:
    def __init__(self, screen, kt):
        self.screen, self.edges = screen, edge_table(screen)
        self.kt = kt[screen.face] if len(screen) else np.zeros(0)


def prepare_layers(screen, bands, context, kt):
    return State(screen, kt)


def layer_rows(state, band, k=1):
    return [band]


def resolve_layers(state, band, rows, context):
    frags = rasterize_band(state.screen, state.edges, np.arange(len(state.screen)), rows)
    lists = defaultdict(list)
    for p, t, q in zip(frags.pixel.tolist(), frags.tri.tolist(), frags.q.tolist()):
        lists[p].append((-q, t))
    pixel, tri = [], []
    for p in sorted(lists):
        for _, t in sorted(lists[p]):
            pixel.append(p)
            tri.append(t)
            if state.kt[t] == 0:
                break
    return layers_of(state.screen, rows, np.array(pixel, np.int64), np.array(tri, np.int64),
                     context.perspective)
