"""The pipeline, stage by stage: load -> geometry -> camera -> cull -> clip -> HSR -> shade -> write.

Each stage is a plain function over numpy arrays; `render_scene` strings them together
band by band (bands bound the memory of fragments and buffers, and two bands run at once
on two cores), and `Stats` records what each stage cost and what it did. `render(scene,
**options) -> Image` is the Python API, and this module is callable as it:
`cg4render.render("scene.yaml", shade="phong")` (docs/api.md).
"""

from __future__ import annotations

import dataclasses
import itertools
import os
import sys
import tempfile
import threading
import time
import types
from collections import deque
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass, field

import numpy as np

from cg4render import hsr as hsr_registry
from cg4render import kernels, stages
from cg4render.errors import UserError
from cg4render.geometry.mesh import (
    SMOOTH_PRIMITIVES,
    check_extent,
    check_precision_limits,
    inside_out,
    load_object_mesh,
    recentred,
    vertex_boxes,
    world_from_object,
)
from cg4render.hsr.contract import HsrContext
from cg4render.io.bands import BandPixels, ImageAssembler, ScanlineWriter
from cg4render.io.image import OUTPUT_FORMATS
from cg4render.memory import retain_freed_memory
from cg4render.pipeline.raster import BAND_PIXELS, Band, ScreenTriangles, image_bands
from cg4render.pipeline.samples import grid_side, pixel_samples, resolve_samples
from cg4render.pipeline.screen import scene_to_screen
from cg4render.post import HALFTONE_CELL_METHODS, HALFTONE_METHODS
from cg4render.scene import Scene, load_scene
from cg4render.shading.light import default_lights
from cg4render.shading.shader import AA_MODES, Shader

DEFAULT_HALFTONE = "3x3"
#: --shade: the shading models, and "halftone" (Phong, then the DEFAULT_HALFTONE).
SHADE_MODELS = ("flat", "gouraud", "phong", "halftone")


@dataclass
class RenderOptions:
    hsr: str = "zbuffer"
    shade: str = "phong"
    width: int | None = None
    height: int | None = None
    cull: bool = True
    interp: str = "perspective"
    precision: str = "float64"
    halftone: str | None = None
    keep_size: bool = False
    linear: bool = False
    bit_depth: int = 8
    max_pixels: int = 16384 * 16384
    band_pixels: int = BAND_PIXELS
    threads: int = 2
    keep_buffers: bool = True     # depth / primid / objectid images (EXR, compare)
    samples: int | None = None    # samples per pixel (1, 4, 16, 64); None: the scene's
    aa: str = "msaa"              # with samples > 1: "msaa" or "ssaa"
    normals: str = "mesh"         # "ideal": Phong takes smooth primitives' exact normals

    def ineffective(self, output: str) -> list[str]:
        """One line for each option that would change nothing when writing `output`."""
        lines = []
        if self.keep_size and self.halftone_method not in HALFTONE_CELL_METHODS:
            lines.append("--keep-size does nothing without a 2x2 or 3x3 halftone")
        ext = os.path.splitext(output)[1].lower()
        fmt = OUTPUT_FORMATS.get(ext)
        if fmt is not None and fmt.linear:
            if self.linear:
                lines.append(f"--linear does nothing for {ext} (it is always linear float)")
            if self.bit_depth != 8:
                lines.append(f"--bit-depth {self.bit_depth} does nothing for {ext} "
                             "(it is always float)")
        return lines

    @property
    def shading_model(self) -> str:
        return "phong" if self.shade == "halftone" else self.shade

    @property
    def halftone_method(self) -> str | None:
        if self.halftone:
            return self.halftone
        return DEFAULT_HALFTONE if self.shade == "halftone" else None


class Stats:
    """Per-stage wall times, counters and notes of one render (thread-safe)."""

    def __init__(self):
        self.seconds: dict = {}
        self.counts: dict = {}
        self.notes: dict = {}
        self.warnings: list = []     # one line each, printed on stderr unless --quiet
        self._lock = threading.Lock()
        self._start = time.perf_counter()
        self.wall = None
        self.progress = None   # called (bands done, bands total) after each band, if set

    @contextmanager
    def stage(self, name: str):
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.add_time(name, time.perf_counter() - t0)

    def add_time(self, name: str, seconds: float):
        with self._lock:
            self.seconds[name] = self.seconds.get(name, 0.0) + seconds

    def add(self, name: str, count: int):
        with self._lock:
            self.counts[name] = self.counts.get(name, 0) + int(count)

    def peak(self, name: str, count: int):
        """Keep the largest count seen under `name`."""
        with self._lock:
            self.counts[name] = max(self.counts.get(name, 0), int(count))

    def note(self, name: str, text: str):
        with self._lock:
            self.notes.setdefault(name, text)

    def warn(self, text: str):
        with self._lock:
            self.warnings.append(text)

    def finish(self):
        self.wall = time.perf_counter() - self._start

    def total_seconds(self) -> float:
        return self.wall if self.wall is not None else time.perf_counter() - self._start

    def format_table(self) -> str:
        lines = [f"{'stage':<22}{'seconds':>10}"]
        lines += [f"{name:<22}{sec:>10.4f}" for name, sec in self.seconds.items()]
        lines.append(f"{'total (wall)':<22}{self.total_seconds():>10.4f}")
        lines.append("")
        lines += [f"{name:<22}{count:>10}" for name, count in self.counts.items()]
        notes = dict(self.notes)
        if self.counts.get("lit points") and not self.counts.get("specular points"):
            notes["specular"] = "skipped (ks = 0)"
        if notes:
            lines.append("")
            lines += [f"{name:<22}{text}" for name, text in notes.items()]
        return "\n".join(lines)


@dataclass
class RenderResult:
    """rgb : (h, w, 3) float32 linear; alpha : (h, w) float32; depth : (h, w) float
    (eye-space, +inf empty); face, obj : (h, w) int64 (-1 empty), None if not kept: face
    is the scene-wide face index (objects' faces in scene order), `primid` the face's row
    in its own mesh; object_face_start : (objects + 1,) int64, the first face of each."""

    rgb: np.ndarray | None
    alpha: np.ndarray | None
    depth: np.ndarray | None
    face: np.ndarray | None
    obj: np.ndarray | None
    stats: Stats = field(default_factory=Stats)
    size: tuple | None = None     # (width, height) when the image went straight to a file
    object_face_start: np.ndarray | None = None
    # (h, w) bool, with samples > 1 and buffers kept: edge pixels, whose samples see a
    # surface and the background, two objects, or one object at two depths (see
    # samples.resolve_samples); None otherwise
    mixed: np.ndarray | None = None
    # the EXR's extra channels through glass: (h, w) float32 surfaces composited per
    # pixel, (h, w, 3) float32 alpha per channel (coloured glass); None otherwise
    layers: np.ndarray | None = None
    channel_alpha: np.ndarray | None = None
    # (3,) with samples > 1: the background rgb is composited over, which the EXR's
    # premultiplied RGB leaves out (RGB = rgb - (1 - A_c) background); None otherwise
    background: np.ndarray | None = None

    @property
    def primid(self):
        """(h, w) int64, the face's row in its mesh as loaded (-1 empty), or None."""
        if self.face is None:
            return None
        from cg4render.io.bands import mesh_local_rows
        return mesh_local_rows(self.face, self.obj, self.object_face_start)

    @property
    def width(self):
        return self.rgb.shape[1] if self.rgb is not None else self.size[0]

    @property
    def height(self):
        return self.rgb.shape[0] if self.rgb is not None else self.size[1]


# ---------------------------------------------------------------------------------------
# Stages

def worker_pool(workers: int):
    """A context of the render's thread pool: a ThreadPoolExecutor of `workers` threads,
    or None for one (every stage then runs on the calling thread; concurrent.futures is
    not even imported)."""
    if workers <= 1:
        return nullcontext(None)
    from concurrent.futures import ThreadPoolExecutor

    return ThreadPoolExecutor(max_workers=workers)


def image_size(scene: Scene, options: RenderOptions):
    """(width, height) of the render; the written image (a grown halftone) must fit too."""
    width = options.width or scene.image.width
    height = options.height or scene.image.height
    out_h, out_w = height, width
    if options.halftone_method:
        from cg4render.post.halftone import output_shape
        out_h, out_w = output_shape(height, width, options.halftone_method, options.keep_size)
    from_scene = options.width is None or options.height is None
    for w, h in {(width, height), (out_w, out_h)}:
        if w * h > options.max_pixels:
            raise UserError(f"image {w}x{h} has {w * h} pixels, over the limit of "
                            f"{options.max_pixels} (--max-pixels)", scene.path,
                            getattr(scene.image, "line", None) if from_scene else None)
    return width, height


def render_scene(scene: Scene, options: RenderOptions, stats: Stats | None = None,
                 meshes=None, sink=None) -> RenderResult:
    """Render a loaded scene to linear float buffers.

    sink : where finished bands go (see cg4render.io.bands); None assembles the whole image
    into the result. With a sink (a file being streamed) the result holds no image.
    """
    stats = stats or Stats()
    retain_freed_memory()              # freed temporaries reused, not refaulted (memory.py)
    dtype = np.dtype(options.precision)
    width, height = image_size(scene, options)
    if not hsr_registry.is_available(options.hsr):
        raise UserError(f"HSR algorithm '{options.hsr}' is not available "
                        f"(available: {', '.join(hsr_registry.available())})")
    if meshes is None:
        with stats.stage(stages.LOAD_MESHES):
            meshes = [load_object_mesh(o, scene.path) for o in scene.objects]
    boxes = vertex_boxes(meshes)
    scene = recentred(scene, meshes, boxes)   # far from the origin: move it there, in float64
    check_extent(scene, meshes, options.precision, boxes)
    check_precision_limits(scene, options.precision)
    model = options.shading_model
    workers = max(1, options.threads)
    kernels.preload()                          # before any worker starts (kernels.preload)
    with worker_pool(workers) as pool:
        # a warning only, from the meshes alone: on a worker while this thread renders
        inside_out_checked = pool.submit(warn_inside_out, scene, meshes, stats) \
            if workers > 1 else warn_inside_out(scene, meshes, stats)
        normals_done = []

        def compute_normals_apart(normals):
            if workers > 1:
                normals_done.append(pool.submit(timed, normals))

        seen = scene_to_screen(scene, meshes, width, height, dtype, options.cull,
                               model != "flat", stats, pool, workers,
                               on_geometry=compute_normals_apart)
        stats.note("vertex normals", "computed" if model != "flat"
                   else "skipped (flat shading)")
        g, screen, eye = seen.geometry, seen.screen, seen.eye
        lights = default_lights(seen.camera_from_world) if scene.default_lights \
            else scene.lights
        stats.note("lights", ", ".join(light.type for light in lights) or "none")
        samples = sample_count(scene, options)
        k = grid_side(samples)
        if k > 1:
            stats.note("samples", f"{samples} per pixel ({options.aa})")
            screen = sample_screen(screen, k)
        with stats.stage(stages.BANDS):
            bands = image_bands(width, height, max(1, options.band_pixels // samples))
            hsr_bands = [sample_band(b, k) for b in bands]
            algorithm = hsr_registry.algorithm(options.hsr)
        context = HsrContext(pool=pool, threads=workers, stats=stats,
                             perspective=options.interp == "perspective", samples=k)
        # the algorithms order the surfaces by one kt per face: only whether it is 0
        # (opaque) matters to them; coloured glass's largest channel says that
        order_kt = None if seen.kt is None else seen.kt.reshape(len(seen.kt), -1).max(axis=1)
        if seen.kt is not None:
            if not hasattr(algorithm, "prepare_layers"):
                raise UserError(f"HSR algorithm '{options.hsr}' renders opaque surfaces "
                                "only; this scene has opacity < 1", scene.path)
            stats.note("transmission", f"{int(np.count_nonzero(order_kt > 0))} "
                       "transmitting faces")
        with stats.stage(stages.detailed(stages.HSR_PREPARE, options.hsr)):
            if seen.kt is None:
                state = algorithm.prepare(screen, hsr_bands, context)
            else:
                state = algorithm.prepare_layers(screen, hsr_bands, context, order_kt)
        def lit_shader() -> Shader:
            """The Shader, once the normals are in the geometry."""
            with stats.stage(stages.NORMALS_WAIT if normals_done else stages.NORMALS):
                (face_n, shading), seconds = \
                    normals_done[0].result() if normals_done else timed(seen.normals)
                g.set_normals(face_n, shading)
            stats.note("normals", f"{seconds:.4f} s" + (" on a second thread"
                                                        if normals_done else ""))
            with stats.stage(stages.detailed(stages.SHADE_SETUP, model)):
                return Shader(model, g, lights, eye, stats,
                              ideal=ideal_surfaces(scene, options), lit_behind=seen.lit_behind)

        # with the normals on a second thread, opaque bands resolve their visibility
        # (which needs no normal) on this one while they are computed
        if normals_done and seen.kt is None:
            shader = Deferred(lit_shader, normals_done[0].done)
        else:
            shader = Deferred.ready(lit_shader())
        if sink is None:
            sink = ImageAssembler(width, height, scene.image.background,
                                  options.keep_buffers, dtype, g.object_face_start,
                                  *glass_channels(scene))
        layered = None if seen.kt is None else layered_band(
            algorithm, state, context, shader.value(), seen.kt, scene.image.background,
            options.aa)
        _render_bands(algorithm, state, context, shader, bands, options, sink, screen, layered)
        if inside_out_checked is not None:
            inside_out_checked.result()
    if isinstance(sink, ImageAssembler):
        result = RenderResult(sink.rgb, sink.alpha, sink.depth, sink.face, sink.obj, stats,
                              object_face_start=g.object_face_start,
                              mixed=sink.mixed if k > 1 else None, layers=sink.layers,
                              channel_alpha=sink.channel_alpha,
                              background=sink.background if k > 1 else None)
    else:
        result = RenderResult(None, None, None, None, None, stats,
                              size=getattr(sink, "size", (width, height)))
    stats.finish()
    return result


def ideal_surfaces(scene: Scene, options: RenderOptions):
    """Per object, (primitive, params, world_from_object) of a smooth primitive, else
    None; None for all unless options.normals == "ideal"."""
    if options.normals == "mesh":
        return None
    if options.normals != "ideal":
        raise ValueError(f"unknown normals {options.normals!r}")
    return [(o.primitive, o.params, world_from_object(o.transform))
            if o.primitive in SMOOTH_PRIMITIVES else None for o in scene.objects]


def sample_count(scene: Scene, options: RenderOptions) -> int:
    """Samples per pixel: the option, else the scene's `image.samples`."""
    samples = options.samples if options.samples is not None else scene.image.samples
    grid_side(samples)                                        # one of SAMPLE_COUNTS
    if options.aa not in AA_MODES:
        raise ValueError(f"unknown anti-aliasing {options.aa!r}")
    return samples


def sample_screen(screen: ScreenTriangles, k: int) -> ScreenTriangles:
    """The triangles in sample-image coordinates: pixel xy times k (exact, k = 2^m).

    Sample (i, j) of pixel (x, y) is then the pixel centre (k x + i, k y + j) of the
    sample image, and the scanline core's exact rules hold at every sample.
    """
    return ScreenTriangles(screen.xy * k, screen.q, screen.z, screen.face, screen.bary,
                           screen.bary_kind)


def sample_band(band: Band, k: int) -> Band:
    """The rows of the sample image that hold the samples of pixel band `band`."""
    return band if k == 1 else Band(k * band.y0, k * band.y1, k * band.width)


def post_process(result: RenderResult, options: RenderOptions):
    """Apply the post stages to the resolved image of `result`, in place.

    The one post stage is the halftone (`options.halftone_method`, None: nothing to do);
    a halftone that grows the image drops the per-pixel buffers, which no longer match.
    Returns the CMYK separations (h, w, 4) float64 of a "cmyk" halftone, else None.
    """
    method = options.halftone_method
    if not method:
        return None
    from cg4render.post.halftone import apply_halftone, cmyk_composite, cmyk_separations

    separations = None
    with result.stats.stage(stages.detailed(stages.HALFTONE, method)):
        rgb = result.rgb.astype(np.float64)
        if method == "cmyk":
            separations = cmyk_separations(rgb)
            toned = cmyk_composite(separations)
        else:
            toned = apply_halftone(rgb, method, keep_size=options.keep_size)
        toned = toned.astype(np.float32)
    if toned.shape[:2] != result.rgb.shape[:2]:
        result.alpha = np.ones(toned.shape[:2], np.float32)
        result.depth = result.face = result.obj = None
        result.layers = result.channel_alpha = None
    result.rgb, result.background = toned, None     # the EXR holds the halftone as toned
    return separations


def timed(fn, *args):
    """(fn(*args), seconds it took)."""
    t0 = time.perf_counter()
    return fn(*args), time.perf_counter() - t0


def layered_band(algorithm, state, context, shader, kt, background, aa="msaa"):
    """band -> (BandPixels, visibility seconds, shading seconds) for scenes with
    transmitting surfaces: the band's per-pixel lists, resolved a window at a time
    (`hsr.layers.layer_rows`: row slices, cut by columns when wide or deep), shaded and
    composited with the over operator.

    With k x k samples (context.samples = k > 1) the lists are the sample image's, over
    windows of whole pixels: an algorithm with `resolve_coverage` (the A-buffer)
    gives per-pixel lists of fragments with coverage masks (`composite_coverage`); any
    other runs its layered method on the k-times finer grid and the samples are
    composited, then box-resolved (`composite_samples`). The band's rgb is then
    premultiplied and its coverage the mean of 1 - prod kt (OpenEXR's convention, as
    for opaque samples)."""
    from cg4render.hsr.layers import report
    from cg4render.shading.composite import composite, composite_coverage, composite_samples

    k = context.samples
    masks = k > 1 and hasattr(algorithm, "resolve_coverage")

    def resolve(band):
        parts, t_vis, t_shade = [], 0.0, 0.0
        hsr_band = sample_band(band, k)
        for rows in algorithm.layer_rows(state, hsr_band, k):
            t0 = time.perf_counter()
            resolve_rows = algorithm.resolve_coverage if masks else algorithm.resolve_layers
            lists = resolve_rows(state, hsr_band, rows, context)
            t1 = time.perf_counter()
            if masks:
                c = composite_coverage(lists, shader, kt, aa)
            elif k == 1:
                c = composite(lists, shader, kt, background)
            else:
                c = composite_samples(lists, k, shader, kt, aa)
            t_vis, t_shade = t_vis + t1 - t0, t_shade + time.perf_counter() - t1
            report(context.stats, lists.fragments, c.layers)
            c.pixels = c.pixels + (rows.y0 - hsr_band.y0) // k * band.width
            parts.append(c)
        # windows cut one row slice by columns: their pixels interleave, so sort them
        order = np.argsort(np.concatenate([c.pixels for c in parts]), kind="stable")
        join = lambda name: np.concatenate([getattr(c, name) for c in parts])[order]  # noqa: E731
        alpha = join("alpha").astype(np.float32)
        return BandPixels(band, join("pixels"), join("rgb").astype(np.float32), join("face"),
                          join("depth"), coverage=alpha if k > 1 else None,
                          mixed=join("mixed") if k > 1 else None,
                          alpha=None if k > 1 else alpha, layers=join("layers")), t_vis, t_shade

    return resolve


def finite_rgb(rgb: np.ndarray, repaired: list) -> np.ndarray:
    """(m, 3) float32 colours with NaN -> 0 and +-Inf -> the float32 range: the last guard,
    so no NaN or Inf reaches an image; the count repaired is appended to `repaired`."""
    finite = np.isfinite(rgb)
    if finite.all():
        return rgb
    repaired.append(int(np.count_nonzero(~finite)))
    return np.nan_to_num(rgb, nan=0.0, posinf=np.finfo(np.float32).max, neginf=0.0)


def resolved_band(vb, band, hsr_band, k, shader, screen, aa, perspective, depth, edges,
                  repaired):
    """(BandPixels, the time shading ended) of a band rendered with k x k samples per
    pixel: vb (the sample image's VisibilityBuffer) gathered by pixel, shaded per sample
    (ssaa) or per pixel and primitive (msaa), box-filtered to pixels; the central
    sample's depth is computed if `depth`, the edge pixels too if `edges` as well."""
    blocks = pixel_samples(vb.pixels, band.width, band.y1 - band.y0, k)
    rgb, which = shader.shade_samples(vb, blocks, screen, hsr_band, k, aa, perspective)
    rgb = finite_rgb(rgb.astype(np.float32), repaired)   # per shaded point, before the resolve
    t2 = time.perf_counter()
    face_object = shader.g.face_object
    r = resolve_samples(blocks, k, rgb, which, vb.pixel_face,
                        (lambda rows: vb.interpolated_at(rows)[1]) if depth else None,
                        np.take(face_object, vb.pixel_face) if edges else None)
    return BandPixels(band, r.pixels, r.rgb, r.face, r.depth, r.coverage, r.mixed), t2


class Deferred:
    """A value made once, by make(), when first asked for (from any thread; the others
    wait); `can_make()` says whether making it now would not wait."""

    def __init__(self, make, can_make):
        self._make, self.can_make = make, can_make
        self._lock, self._made = threading.Lock(), []

    @classmethod
    def ready(cls, value):
        made = cls(None, lambda: True)
        made._made.append(value)
        return made

    def value(self):
        with self._lock:
            if not self._made:
                self._made.append(self._make())
            return self._made[0]


# bands resolved ahead on the render thread while the normals are computed (each holds
# its VisibilityBuffer, at most a band's pixels)
RESOLVED_AHEAD = 16


def _render_bands(algorithm, state, context, shader, bands, options, sink, screen,
                  layered=None) -> None:
    """Visibility and shading band by band, on up to `options.threads` threads.

    Each band is resolved, shaded at its covered pixels only (with context.samples = k
    > 1: at its covered samples, of `screen` in sample-image coordinates, then
    box-filtered to pixels), and handed to
    `sink.put` on its worker thread; `sink.commit` then takes the bands in order on
    this thread. At most 2 bands per worker are in flight, so memory stays bounded by
    the band size whatever the image size. layered : see `layered_band` (scenes with
    transmitting surfaces), None for the opaque path.

    shader : a Deferred Shader. While it cannot be made yet (the normals are still being
    computed on a worker), this thread resolves the visibility of up to RESOLVED_AHEAD
    bands, which the workers then shade.
    """
    stats, pool = context.stats, context.pool
    repaired = []
    # what the sink reads besides colour and coverage: the central sample's depth, the
    # edge pixels (samples.edge_pixels)
    depth = getattr(sink, "wants_depth", True)
    edges = getattr(sink, "wants_edges", False)

    def visible(band):
        """(band's VisibilityBuffer, seconds): the opaque path's first step."""
        t0 = time.perf_counter()
        vb = algorithm.resolve_band(state, sample_band(band, context.samples), context)
        return vb, time.perf_counter() - t0

    def one_band(band, resolved=None):
        k = context.samples
        model = shader.value().model if layered is not None else None
        t0 = time.perf_counter()
        if layered is not None:   # transmitting surfaces: lists, shaded, composited
            finished, seconds_vis, seconds_shade = layered(band)
            t1 = t0 + seconds_vis
            t2 = t3 = t1 + seconds_shade
            finished.rgb = finite_rgb(finished.rgb, repaired)
        else:
            hsr_band = sample_band(band, k)
            vb, seconds_vis = visible(band) if resolved is None else resolved
            lit = shader.value()
            model = lit.model
            t1 = time.perf_counter()
            t0 = t1 - seconds_vis
            if k == 1:
                rgb = lit.shade_points(vb.pixel_face, vb.pixel_bary).astype(np.float32)
                t2 = time.perf_counter()
                finished = BandPixels(band, vb.pixels, finite_rgb(rgb, repaired),
                                      vb.pixel_face, vb.pixel_depth)
            else:
                finished, t2 = resolved_band(vb, band, hsr_band, k, lit, screen,
                                             options.aa, context.perspective, depth,
                                             edges, repaired)
            t3 = time.perf_counter()
        payload = sink.put(finished)
        if k > 1:
            stats.add_time(stages.detailed(stages.RESOLVE, "box"), t3 - t2)
        stats.add_time(stages.detailed(stages.VISIBILITY, options.hsr), t1 - t0)
        stats.add_time(stages.detailed(stages.SHADING, model), t2 - t1)
        stats.add_time(stages.BAND_OUTPUT, time.perf_counter() - t3)
        stats.add("visible pixels", len(finished.pixels))
        return payload

    committed = itertools.count(1)

    def commit(band, payload):
        t0 = time.perf_counter()
        sink.commit(band, payload)
        if sink.STAGE:
            stats.add_time(sink.STAGE, time.perf_counter() - t0)
        done = next(committed)
        if stats.progress is not None:
            stats.progress(done, len(bands))

    workers = max(1, min(options.threads, len(bands)))
    if workers == 1:
        for band in bands:
            commit(band, one_band(band))
    else:
        upcoming = iter(bands)
        ahead = []                                  # (band, (VisibilityBuffer, seconds))
        while layered is None and len(ahead) < RESOLVED_AHEAD and not shader.can_make():
            band = next(upcoming, None)
            if band is None:
                break
            ahead.append((band, visible(band)))
        if ahead:
            stats.add("bands resolved ahead", len(ahead))
        pending = deque((band, pool.submit(one_band, band, resolved))
                        for band, resolved in ahead)
        for band in itertools.islice(upcoming, 2 * workers):
            pending.append((band, pool.submit(one_band, band)))
        while pending:
            band, future = pending.popleft()
            commit(band, future.result())
            for more in itertools.islice(upcoming, 1):
                pending.append((more, pool.submit(one_band, more)))
    if repaired:
        stats.add("non-finite pixels repaired", sum(repaired))


# ---------------------------------------------------------------------------------------
# To a file

def warn_inside_out(scene: Scene, meshes, stats: Stats) -> None:
    """A warning for each closed mesh wound inside out (culling would show its inside)."""
    for k, (obj, mesh) in enumerate(zip(scene.objects, meshes)):
        if inside_out(mesh):
            name = obj.primitive or os.path.basename(obj.mesh)
            fix = "false" if obj.flip_winding else "true"
            stats.warn(f"{scene.path}:{obj.line}: object {k + 1} ({name}) is inside out "
                       f"(negative volume): set `flip_winding: {fix}`")


def render_to_file(scene_path: str, output: str, options: RenderOptions, meshes=None,
                   separations: str | None = None, progress=None) -> RenderResult:
    """Load, render, post-process and write atomically; nothing is written if anything fails.

    Bands stream into the file as they finish (halftoned band by band when a halftone
    is asked for: cg4render.post.halftone.stream), so memory is bounded by the band,
    not by the image.

    meshes : the scene's meshes, already loaded (benchmarks), or None to load them.
    separations : with a "cmyk" halftone, also write the four plates STEM_c.png ...
        STEM_k.png under this stem (its folder is created if missing).
    progress : called (bands done, bands total) after each band (a terminal's line).
    """
    from cg4render.io.image import check_distinct, check_writable

    outputs = [output]
    if separations:
        from cg4render.post.halftone import separation_paths
        from cg4render.post.halftone.cmyk import make_plate_folder

        if options.halftone_method != "cmyk":
            raise UserError(f"--separations needs --halftone cmyk "
                            f"(not {options.halftone_method or 'no halftone'})")
        outputs += separation_paths(separations)
    options.keep_buffers = check_output(output, options).aovs
    check_distinct(outputs, {"scene file": scene_path})
    if separations:
        make_plate_folder(separations)
        for path in outputs[1:]:
            check_writable(path)
    stats = Stats()
    stats.progress = progress
    with stats.stage(stages.LOAD_SCENE):
        scene = load_scene(scene_path)
    width, height = image_size(scene, options)
    if meshes is None:
        with stats.stage(stages.LOAD_MESHES):
            meshes = [load_object_mesh(o, scene.path) for o in scene.objects]
    face_start = np.cumsum([0] + [len(m.faces) for m in meshes])
    transmits, coloured = glass_channels(scene)
    if options.halftone_method:  # the post stage runs band by band, in order
        from cg4render.post.halftone.stream import HalftoneWriter

        writer = HalftoneWriter(output, width, height, scene.image.background,
                                options.halftone_method, options.keep_size, options.linear,
                                options.bit_depth, np.dtype(options.precision), face_start,
                                separations, layers=transmits, coloured=coloured)
    else:  # bands stream into the file as they finish
        writer = ScanlineWriter(output, width, height, scene.image.background, options.linear,
                                options.bit_depth, np.dtype(options.precision), face_start,
                                layers=transmits, coloured=coloured)
    with writer:
        result = render_scene(scene, options, stats, meshes, sink=writer)
    stats.finish()
    return result


def glass_channels(scene: Scene) -> tuple:
    """(layers, coloured): whether the render's EXR holds the `layers` channel (some
    surface transmits) and AR, AG, AB (some transmits per channel, coloured glass)."""
    opacity = [o.material.opacity for o in scene.objects]
    return (any(np.min(o) < 1 for o in opacity),
            any(np.ndim(o) == 1 and np.min(o) < 1 for o in opacity))


def check_output(output: str, options: RenderOptions):
    """Before rendering: `output` can be written, in a format that holds `options`'
    bit depth. Returns its OutputFormat; UserError otherwise."""
    from cg4render.io.image import check_writable, format_of

    check_writable(output)
    fmt = format_of(output)
    if not fmt.linear and options.bit_depth not in fmt.bit_depths:
        raise UserError(f"--bit-depth {options.bit_depth}: {os.path.splitext(output)[1]} "
                        f"files hold {' or '.join(map(str, fmt.bit_depths))} bits", output)
    return fmt


def exr_rgb(result: RenderResult) -> np.ndarray:
    """(h, w, 3) float32 the EXR's RGB of a whole-image render: with samples premultiplied,
    rgb - (1 - A_c) background (A_c per channel through coloured glass), as the bands'
    `io.bands.dense_rgb`; else rgb."""
    if result.background is None:
        return result.rgb
    a = result.channel_alpha if result.channel_alpha is not None else result.alpha[..., None]
    return (result.rgb - (1 - a) * np.asarray(result.background, np.float32)).astype(np.float32)


def write_result(output: str, result: RenderResult, options: RenderOptions) -> None:
    from cg4render.io import image

    fmt = image.format_of(output)
    if fmt.aovs:
        h, w = result.rgb.shape[:2]
        empty = result.face is None
        image.write_exr(output, exr_rgb(result), result.alpha,
                        np.full((h, w), np.inf) if empty else result.depth,
                        np.full((h, w), -1) if empty else result.primid,
                        np.full((h, w), -1) if empty else result.obj,
                        result.layers, result.channel_alpha)
    elif fmt.linear:
        image.write_pixels(output, np.ascontiguousarray(result.rgb, np.float32))
    else:
        image.write_png(output, result.rgb, linear=options.linear, bit_depth=options.bit_depth)


# ---------------------------------------------------------------------------------------
# The Python API: cg4render.render(scene, **options) -> Image

#: Values an option may take, where they are a fixed list (the CLI's click.Choice).
OPTION_CHOICES = {
    "hsr": tuple(hsr_registry.names()),
    "shade": SHADE_MODELS,
    "interp": ("perspective", "screen"),
    "precision": ("float64", "float32"),
    "halftone": (None, *HALFTONE_METHODS),
    "bit_depth": (8, 16),
}
#: Options that are whole numbers >= 1 (None keeps the scene's value for the size).
OPTION_COUNTS = ("width", "height", "max_pixels", "threads")
#: Options that are True or False.
OPTION_FLAGS = ("cull", "keep_size", "linear")


@dataclass
class Image:
    """A rendered image and its buffers, as the renderer's EXR holds them.

    rgb : (h, w, 3) float32
        Linear light, not clamped (values above 1 kept).
    alpha : (h, w) float32
        1 where a surface is seen, 0 on the background.
    depth : (h, w) float64 (float32 with precision="float32")
        Eye-space depth along the view axis; +inf on the background.
    primid : (h, w) int64
        The face's row in its mesh as loaded; -1 on the background.
    objectid : (h, w) int64
        The object's index in the scene's `objects:` list; -1 on the background.
    stats : cg4render.render.Stats
        Seconds per stage, counts and notes (`stats.format_table()` is `--stats`).

    depth, primid and objectid are None after a 2x2 / 3x3 halftone that grows the image
    (its pixels are no longer the render's).
    """

    rgb: np.ndarray
    alpha: np.ndarray
    depth: np.ndarray | None
    primid: np.ndarray | None
    objectid: np.ndarray | None
    stats: object
    _result: object = dataclasses.field(repr=False)
    _options: object = dataclasses.field(repr=False)

    @property
    def width(self) -> int:
        return self.rgb.shape[1]

    @property
    def height(self) -> int:
        return self.rgb.shape[0]

    def save(self, path: str | os.PathLike) -> str:
        """Write the image as the CLI would (the format follows the extension; through a
        temporary file and a rename). Returns the path."""
        path = os.fspath(path)
        check_output(path, self._options)
        write_result(path, self._result, self._options)
        return path

    def _repr_png_(self) -> bytes:
        """The image as an 8-bit sRGB PNG, for notebooks (IPython calls this)."""
        from cg4render.io.image import write_png

        with tempfile.TemporaryDirectory() as folder:
            path = os.path.join(folder, "image.png")
            write_png(path, self.rgb)
            with open(path, "rb") as fh:
                return fh.read()


def render_options(**options):
    """The CLI's options by name -> a checked RenderOptions; UserError for a bad one."""
    known = [f.name for f in dataclasses.fields(RenderOptions) if f.name != "keep_buffers"]
    for name, value in options.items():
        if name not in known:
            import difflib

            hint = difflib.get_close_matches(name, known, n=1)
            extra = f" (did you mean '{hint[0]}'?)" if hint else f" (options: {', '.join(known)})"
            raise UserError(f"unknown render option '{name}'{extra}")
        if name in OPTION_CHOICES and value not in OPTION_CHOICES[name]:
            shown = ", ".join(repr(c) for c in OPTION_CHOICES[name])
            raise UserError(f"{name}={value!r} is not one of {shown}")
        if name in OPTION_COUNTS and value is not None and (
                isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1):
            raise UserError(f"{name}={value!r} must be a whole number >= 1")
        if name in OPTION_FLAGS and not isinstance(value, bool):
            raise UserError(f"{name}={value!r} must be True or False")
    return RenderOptions(**options, keep_buffers=True)


def load_any_scene(scene):
    """A scene from a path, a dict shaped like the YAML, or a loaded Scene."""
    from cg4render.scene import document_from_data, scene_from_document

    if isinstance(scene, Scene):
        return scene
    if isinstance(scene, (str, os.PathLike)):
        return load_scene(scene)
    if isinstance(scene, dict):
        # named "<dict>" in errors; relative mesh paths start from the working folder
        return scene_from_document(document_from_data(scene), "<dict>")
    raise UserError(f"a scene is a path, a dict or a Scene, not {type(scene).__name__}")


def render(scene, **options) -> Image:
    """Render a scene; the Python face of `cg4render SCENE [options]`.

    Parameters
    ----------
    scene : str, os.PathLike, dict or cg4render.scene.Scene
        A scene file, a dict shaped like the YAML (relative mesh paths from the working
        folder), or a loaded Scene.
    **options
        The render command's options: hsr, shade, width, height, cull, interp,
        precision, halftone, keep_size, linear, bit_depth, max_pixels, threads.

    Returns
    -------
    Image

    Raises
    ------
    cg4render.UserError
        Bad scene or option; str() is the CLI's one-line message.
    """
    opts = render_options(**options)
    stats = Stats()
    with stats.stage(stages.LOAD_SCENE):
        loaded = load_any_scene(scene)
    result = render_scene(loaded, opts, stats)
    post_process(result, opts)
    return Image(rgb=result.rgb, alpha=result.alpha, depth=result.depth,
                 primid=result.primid, objectid=result.obj, stats=result.stats,
                 _result=result, _options=opts)


class _CallableModule(types.ModuleType):
    """This module, callable: `cg4render.render(scene, **options)` is `render` above (the
    package attribute `cg4render.render` is this module once it is imported)."""

    def __call__(self, scene, **options):
        return render(scene, **options)


sys.modules[__name__].__class__ = _CallableModule
