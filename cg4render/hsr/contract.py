"""The contract every hidden-surface algorithm implements: prepare once, resolve per band.

An algorithm answers one question, "which surface is seen at each pixel", as a
VisibilityBuffer per band, so any algorithm combines with any shading and two answers
can be diffed by primitive id. The whole contract:

    state = algorithm.prepare(screen, bands, context)      # whole-image work
    vb = algorithm.resolve_band(state, band, context)      # one band, any thread

`prepare` runs once on the calling thread (binning, sorting, splitting, subdividing)
and may share its work over `context.pool` with at most `context.threads` threads;
`resolve_band` runs on the pool's threads, several bands at once, so it must only read
`state`. A module with these two functions is an algorithm, as is any object with
them as methods.

A scene with transmitting surfaces (some material's opacity < 1) needs, per pixel, the
ordered list of surfaces up to the first opaque one, not one surface; for it an
algorithm also implements (`LayeredHsrAlgorithm`, see hsr.layers):

    state = algorithm.prepare_layers(screen, bands, context, kt)   # kt (f,) per face
    for rows in algorithm.layer_rows(state, band, k):              # windows of a band
        layers = algorithm.resolve_layers(state, band, rows, context)

With k x k samples per pixel these run on the sample image, as `prepare` and
`resolve_band` do. An algorithm may also give per-pixel lists of fragments with coverage
masks over a pixel's samples (the A-buffer), used in place of `resolve_layers` then:

    lists = algorithm.resolve_coverage(state, band, rows, context)  # hsr.layers.CoverageLists
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

if TYPE_CHECKING:  # the registry (and the CLI's choices) load without numpy
    from concurrent.futures import Executor

    from cg4render.hsr.layers import Layers
    from cg4render.hsr.visibility import VisibilityBuffer
    from cg4render.pipeline.raster import Band, ScreenTriangles


@dataclass
class HsrContext:
    """What an algorithm may use besides the triangles.

    pool : the render's thread pool (None: work on the calling thread only)
    threads : how many threads the algorithm may keep busy (`--threads`)
    stats : the render's Stats (`add`, `add_time`, `peak`, `note`), or None
    perspective : perspective-correct barycentrics (False: screen-space, the textbook rule)
    samples : samples per pixel side (1: one sample at the pixel centre)
    """

    pool: Executor | None = None
    threads: int = 1
    stats: Any = None
    perspective: bool = True
    samples: int = 1

    def map(self, fn, items) -> list:
        """[fn(item) for item in items], over the pool when there is one and threads > 1."""
        if self.pool is None or self.threads <= 1:
            return [fn(item) for item in items]
        return list(self.pool.map(fn, items))


@runtime_checkable
class HsrAlgorithm(Protocol):
    """A hidden-surface removal algorithm (see the module docstring)."""

    def prepare(self, screen: ScreenTriangles, bands: list, context: HsrContext) -> Any:
        """Whole-image state from the screen triangles (n,) and the image's bands."""

    def resolve_band(self, state: Any, band: Band, context: HsrContext) -> VisibilityBuffer:
        """The VisibilityBuffer of one band of the image."""


@runtime_checkable
class LayeredHsrAlgorithm(HsrAlgorithm, Protocol):
    """An algorithm that also resolves transmitting surfaces (see the module docstring)."""

    def prepare_layers(self, screen: ScreenTriangles, bands: list, context: HsrContext,
                       kt: Any) -> Any:
        """Whole-image state; kt : (f,) transmission coefficient 1 - opacity per face."""

    def layer_rows(self, state: Any, band: Band, k: int = 1) -> list:
        """The windows (Bands, columns set when cut) of `band` to resolve one at a time
        (bounded memory), each of whole pixels of k x k samples."""

    def resolve_layers(self, state: Any, band: Band, rows: Band,
                       context: HsrContext) -> Layers:
        """Per pixel of `rows`, the surfaces seen, in order, up to the first opaque one."""
