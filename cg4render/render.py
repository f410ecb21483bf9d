"""The pipeline, stage by stage: load -> geometry -> camera -> cull -> clip -> HSR -> shade -> write.

Each stage is a plain function over numpy arrays; `render_scene` strings them together
band by band (bands bound the memory of fragments and buffers, and two bands run at once
on two cores), and `Stats` records what each stage cost and what it did.
"""

from __future__ import annotations

import inspect
import itertools
import threading
import time
from collections import deque
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

from cg4render import hsr as hsr_registry
from cg4render.pipeline.camera import frame_bounding_sphere, lookat, perspective
from cg4render.pipeline.chunks import map_chunks
from cg4render.pipeline.clip import ClipTriangles, clip_planes, clip_triangles, plane_distance
from cg4render.errors import UserError
from cg4render.pipeline.cull import cross3, front_facing, front_facing_cross
from cg4render.shading.light import default_lights
from cg4render.geometry.mesh import SMOOTH_PRIMITIVES, apply_affine, check_extent, \
    face_normals, load_object_mesh, recentred, unit, vertex_normals, world_from_object
from cg4render.io.bands import BandPixels, ImageAssembler, ScanlineWriter
from cg4render.pipeline.raster import BAND_PIXELS, Band, ScreenTriangles, image_bands, \
    project_vertices, screen_from_vertices, to_screen
from cg4render.pipeline.samples import grid_side, resolve_samples
from cg4render.scene import Scene, load_scene
from cg4render.shading.shader import Geometry, Shader

DEFAULT_HALFTONE = "3x3"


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
        self._lock = threading.Lock()
        self._start = time.perf_counter()
        self.wall = None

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

    def note(self, name: str, text: str):
        with self._lock:
            self.notes.setdefault(name, text)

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
        if self.notes:
            lines.append("")
            lines += [f"{name:<22}{text}" for name, text in self.notes.items()]
        return "\n".join(lines)


@dataclass
class RenderResult:
    """rgb : (h, w, 3) float32 linear; alpha : (h, w) float32; depth : (h, w) float
    (eye-space, +inf empty); face, obj : (h, w) int64 (-1 empty), None if not kept."""

    rgb: np.ndarray | None
    alpha: np.ndarray | None
    depth: np.ndarray | None
    face: np.ndarray | None
    obj: np.ndarray | None
    stats: Stats = field(default_factory=Stats)
    size: tuple | None = None     # (width, height) when the image went straight to a file
    # (h, w) bool, with samples > 1 and buffers kept: edge pixels, whose samples see a
    # surface and the background, two objects, or one object at two depths (see
    # samples.resolve_samples); None otherwise
    mixed: np.ndarray | None = None

    @property
    def width(self):
        return self.rgb.shape[1] if self.rgb is not None else self.size[0]

    @property
    def height(self):
        return self.rgb.shape[0] if self.rgb is not None else self.size[1]


# ---------------------------------------------------------------------------------------
# Stages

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


def build_geometry(scene: Scene, meshes, need_vertex_normals: bool, dtype) -> Geometry:
    """All objects transformed to world space and joined into one Geometry."""
    g, normals = geometry_without_normals(scene, meshes, need_vertex_normals, dtype)
    g.face_normals, g.vertex_normals = normals()
    return g


def geometry_without_normals(scene: Scene, meshes, need_vertex_normals: bool, dtype):
    """(Geometry whose normals are None, a function computing (face, vertex) normals).

    The normals are only needed by shading, so render_scene computes them on a second
    thread while culling, clipping and binning run on the first.
    """
    positions, faces, normals_from_file, face_object, vertex_object = [], [], [], [], []
    offset = 0
    for k, (obj, mesh) in enumerate(zip(scene.objects, meshes)):
        m = world_from_object(obj.transform)
        world = apply_affine(m, mesh.vertices.astype(dtype))[:, :3]
        f = mesh.faces
        if np.linalg.det(m[:3, :3]) < 0:     # a mirror flips the winding: restore it
            f = f[:, ::-1]
        positions.append(world)
        faces.append(f + offset)
        face_object.append(np.full(len(f), k, np.int64))
        vertex_object.append(np.full(len(world), k, np.int64))
        if mesh.vertex_normals is not None:  # normals transform by the inverse transpose
            n = mesh.vertex_normals @ np.linalg.inv(m[:3, :3])
            normals_from_file.append(unit(n.astype(dtype)))
        else:
            normals_from_file.append(None)
        offset += len(world)
    positions = np.concatenate(positions)
    faces = np.concatenate(faces)

    def normals():
        fn = face_normals(np.take(positions, faces, axis=0))
        vn = None
        if need_vertex_normals:
            averaged = vertex_normals(positions, faces, fn)
            starts = np.cumsum([0] + [len(m.vertices) for m in meshes])
            for k, n in enumerate(normals_from_file):
                if n is not None:
                    averaged[starts[k]:starts[k + 1]] = n
            vn = averaged
        return fn, vn

    mats = [o.material for o in scene.objects]
    return Geometry(
        positions=positions, faces=faces, face_object=np.concatenate(face_object),
        object_face_start=np.cumsum([0] + [len(m.faces) for m in meshes]),
        face_normals=None, vertex_normals=None, vertex_object=np.concatenate(vertex_object),
        material_color=np.array([m.color for m in mats], dtype),
        material_ka=np.array([m.ka for m in mats], dtype),
        material_kd=np.array([m.kd for m in mats], dtype),
        material_ks=np.array([m.ks for m in mats], dtype),
        material_shininess=np.array([m.shininess for m in mats], dtype)), normals


def camera_matrices(scene: Scene, positions: np.ndarray, width: int, height: int):
    """(camera, camera_from_world, clip_from_world)."""
    camera = scene.camera or frame_bounding_sphere(positions.astype(np.float64), width, height)
    camera_from_world = lookat(camera.eye, camera.look_at, camera.up)
    clip_from_world = perspective(camera.fov, width / height, camera.near, camera.far) @ \
        camera_from_world
    return camera, camera_from_world, clip_from_world


def front_faces(g: Geometry, eye, pool=None, workers: int = 1) -> np.ndarray:
    """(f,) front_facing of every face, in row chunks: the corners are gathered per
    chunk and never stored (the face normals are computed apart, by mesh.face_normals)."""
    front = np.empty(len(g.faces), bool)

    def chunk(a, b):
        c0, c1, c2 = (np.take(g.positions, g.faces[a:b, k], axis=0) for k in range(3))
        front[a:b] = front_facing_cross(c0, cross3(c1 - c0, c2 - c0), eye)

    map_chunks(pool, workers, chunk, len(g.faces))
    return front


def visible_screen_triangles(g: Geometry, clip_from_world, eye, camera, width, height,
                             cull, stats, front=None, pool=None,
                             workers: int = 1) -> ScreenTriangles:
    """Cull, clip and project: culling, clip_triangles on every triangle, then to_screen,
    with the same result (tests/test_speed_machinery.py keeps that plain path as its oracle).

    Only triangles with a corner outside a clip plane go through the clipper; the rest
    (almost all) are projected from per-vertex values. The result lists the unclipped
    triangles first, in face order, then the clipper's output: exactly the order the
    plane-by-plane clipper gives, which keeps every unclipped triangle in place.
    front : (f,) front_facing of every face, if at hand (see front_faces).
    """
    face_id = np.arange(len(g.faces))
    stats.add("triangles", len(face_id))
    if cull:
        with stats.stage("cull"):
            face_id = face_id[front_facing(g.positions[g.faces], eye) if front is None
                              else front]
        stats.add("front-facing", len(face_id))
    with stats.stage("transform and clip"):
        planes = clip_planes(camera.near, camera.far, width, height)

        def transform_and_test(a, b):
            clip = apply_affine(clip_from_world, g.positions[a:b])      # (k, 4) per vertex
            inside = np.ones(len(clip), dtype=bool)
            for _, plane, offset in planes:
                inside &= plane_distance(clip, plane, offset) >= 0
            return clip, inside

        parts = map_chunks(pool, workers, transform_and_test, len(g.positions))
        clip_v, inside_v = parts[0] if len(parts) == 1 else (
            np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts]))
        corners = np.take(g.faces, face_id, axis=0)                        # (n, 3)
        unclipped = np.take(inside_v, corners[:, 0])
        unclipped &= np.take(inside_v, corners[:, 1])
        unclipped &= np.take(inside_v, corners[:, 2])
        crossing = np.flatnonzero(~unclipped)
        pieces = ClipTriangles(clip_v[corners[crossing]], face_id[crossing],
                               np.broadcast_to(np.eye(3, dtype=clip_v.dtype),
                                               (len(crossing), 3, 3)).copy())
        pieces = clip_triangles(pieces, camera.near, camera.far, width, height, stats)
    stats.add("after clipping", int(unclipped.sum()) + len(pieces))
    with stats.stage("project"):
        projected = project_vertices(clip_v, width, height)
        if len(crossing):
            keep = np.flatnonzero(unclipped)
            kept_corners, kept_face = np.take(corners, keep, axis=0), face_id[keep]
        else:
            kept_corners, kept_face, keep = corners, face_id, face_id
        screen = ScreenTriangles.concat(map_chunks(
            pool, workers, lambda a, b: screen_from_vertices(
                *projected, kept_corners[a:b], kept_face[a:b]), len(keep)))
        if len(pieces):
            screen = ScreenTriangles.concat([screen, to_screen(pieces, width, height)])
    return screen


def render_scene(scene: Scene, options: RenderOptions, stats: Stats | None = None,
                 meshes=None, sink=None) -> RenderResult:
    """Render a loaded scene to linear float buffers.

    sink : where finished bands go (see cg4render.io.bands); None assembles the whole image
    into the result. With a sink (a file being streamed) the result holds no image.
    """
    stats = stats or Stats()
    dtype = np.dtype(options.precision)
    width, height = image_size(scene, options)
    if options.hsr not in hsr_registry.available():
        raise UserError(f"HSR algorithm '{options.hsr}' is not available "
                        f"(available: {', '.join(hsr_registry.available())})")
    if meshes is None:
        with stats.stage("load meshes"):
            meshes = [load_object_mesh(o, scene.path) for o in scene.objects]
    scene = recentred(scene, meshes)   # far from the origin: move it there, in float64
    check_extent(scene, meshes, options.precision)
    model = options.shading_model
    workers = max(1, options.threads)
    with ThreadPoolExecutor(max_workers=workers) as pool:
        with stats.stage("geometry"):
            g, normals = geometry_without_normals(scene, meshes, model != "flat", dtype)
            normals_done = pool.submit(timed, normals) if workers > 1 else None
        stats.note("vertex normals", "computed" if model != "flat"
                   else "skipped (flat shading)")
        camera, camera_from_world, clip_from_world = camera_matrices(scene, g.positions,
                                                                     width, height)
        eye = np.asarray(camera.eye, dtype)
        front = None
        if options.cull:
            with stats.stage("cull"):
                front = front_faces(g, eye, pool, workers)
        lights = default_lights(camera_from_world) if scene.default_lights else scene.lights
        stats.note("lights", ", ".join(l.type for l in lights) or "none")
        screen = visible_screen_triangles(g, clip_from_world, eye, camera, width, height,
                                          options.cull, stats, front, pool, workers)
        del front
        samples = sample_count(scene, options)
        k = grid_side(samples)
        if k > 1:
            stats.note("samples", f"{samples} per pixel ({options.aa})")
            screen = sample_screen(screen, k)
        with stats.stage("bands"):
            bands = image_bands(width, height, max(1, options.band_pixels // samples))
            hsr_bands = [sample_band(b, k) for b in bands]
            algorithm = hsr_registry.algorithm(options.hsr)
        with stats.stage(f"hsr prepare ({options.hsr})"):
            if "pool" in inspect.signature(algorithm.prepare).parameters:
                state = algorithm.prepare(screen, hsr_bands, stats, pool=pool,
                                          workers=workers)
            else:
                state = algorithm.prepare(screen, hsr_bands, stats)
        with stats.stage("normals" if normals_done is None else "normals (wait)"):
            (g.face_normals, g.vertex_normals), seconds = \
                normals_done.result() if normals_done else timed(normals)
        stats.note("normals", f"{seconds:.4f} s" + (" on a second thread" if normals_done
                                                    else ""))
        with stats.stage(f"shade setup ({model})"):
            shader = Shader(model, g, lights, eye, stats, ideal_surfaces(scene, options))
        if sink is None:
            sink = ImageAssembler(width, height, scene.image.background,
                                  options.keep_buffers, dtype, g.object_face_start)
        elif options.halftone_method:
            raise ValueError("halftoning needs the whole image: render without a sink")
        _render_bands(algorithm, state, shader, bands, options, stats, sink, pool,
                      screen, k)
    if isinstance(sink, ImageAssembler):
        result = RenderResult(sink.rgb, sink.alpha, sink.depth, sink.face, sink.obj, stats,
                              mixed=sink.mixed if k > 1 else None)
    else:
        result = RenderResult(None, None, None, None, None, stats, size=(width, height))
    method = options.halftone_method
    if method:
        with stats.stage(f"halftone ({method})"):
            from cg4render.post.halftone import apply_halftone
            toned = apply_halftone(result.rgb.astype(np.float64), method,
                                   keep_size=options.keep_size).astype(np.float32)
        if toned.shape[:2] != result.rgb.shape[:2]:
            result.alpha = np.ones(toned.shape[:2], np.float32)
            result.depth = result.face = result.obj = None
        result.rgb = toned
    stats.finish()
    result.stats = stats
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
    if options.aa not in ("msaa", "ssaa"):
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


def timed(fn, *args):
    """(fn(*args), seconds it took)."""
    t0 = time.perf_counter()
    return fn(*args), time.perf_counter() - t0


def _render_bands(algorithm, state, shader, bands, options, stats, sink, pool, screen,
                  k: int) -> None:
    """Visibility and shading band by band, on up to `options.threads` threads.

    Each band is resolved, shaded at its covered pixels only (with k x k samples per
    pixel: at its covered samples, then box-filtered to pixels), and handed to
    `sink.put` on its worker thread; `sink.commit` then takes the bands in order on
    this thread. At most 2 bands per worker are in flight, so memory stays bounded by
    the band size whatever the image size.
    """
    perspective_interp = options.interp == "perspective"
    repaired = []

    def one_band(band):
        t0 = time.perf_counter()
        hsr_band = sample_band(band, k)
        vb = algorithm.resolve_band(state, hsr_band, perspective_interp, stats)
        t1 = time.perf_counter()
        if k == 1:
            rgb = shader.shade_points(vb.pixel_face, vb.pixel_bary)
        else:
            rgb = shader.shade_samples(vb, screen, hsr_band, k, options.aa,
                                       perspective_interp)
        rgb = rgb.astype(np.float32)
        t2 = time.perf_counter()
        finite = np.isfinite(rgb)
        if not finite.all():  # the last guard: no NaN or Inf reaches an image
            repaired.append(int(np.count_nonzero(~finite)))
            rgb = np.nan_to_num(rgb, nan=0.0, posinf=np.finfo(np.float32).max, neginf=0.0)
        if k == 1:
            finished = BandPixels(band, vb.pixels, rgb, vb.pixel_face, vb.pixel_depth)
        else:
            obj = np.searchsorted(shader.g.object_face_start, vb.pixel_face, "right") - 1
            r = resolve_samples(band.width, band.y1 - band.y0, k, vb.pixels, rgb,
                                vb.pixel_face, vb.pixel_depth, obj)
            finished = BandPixels(band, r.pixels, r.rgb, r.face, r.depth, r.coverage,
                                  r.mixed)
        t3 = time.perf_counter()
        payload = sink.put(finished)
        if k > 1:
            stats.add_time("resolve (box)", t3 - t2)
        stats.add_time(f"visibility ({options.hsr})", t1 - t0)
        stats.add_time(f"shading ({shader.model})", t2 - t1)
        stats.add_time("band output", time.perf_counter() - t3)
        stats.add("visible pixels", len(finished.pixels))
        return payload

    def commit(band, payload):
        t0 = time.perf_counter()
        sink.commit(band, payload)
        if sink.STAGE:
            stats.add_time(sink.STAGE, time.perf_counter() - t0)

    workers = max(1, min(options.threads, len(bands)))
    if workers == 1:
        for band in bands:
            commit(band, one_band(band))
    else:
        pending = deque()
        upcoming = iter(bands)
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

def render_to_file(scene_path: str, output: str, options: RenderOptions,
                   meshes=None) -> RenderResult:
    """Load, render and write atomically; nothing is written if anything fails.

    meshes : the scene's meshes, already loaded (benchmarks), or None to load them.
    """
    from cg4render.io.image import check_writable, output_format

    check_writable(output)
    ext = output_format(output)
    options.keep_buffers = ext == ".exr"
    stats = Stats()
    with stats.stage("load scene"):
        scene = load_scene(scene_path)
    image_size(scene, options)
    if options.halftone_method:  # halftoning needs the whole image
        result = render_scene(scene, options, stats, meshes)
        with stats.stage("write"):
            write_result(output, result, options)
    else:  # bands stream into the file as they finish
        if meshes is None:
            with stats.stage("load meshes"):
                meshes = [load_object_mesh(o, scene.path) for o in scene.objects]
        width, height = image_size(scene, options)
        writer = ScanlineWriter(output, width, height, scene.image.background, options.linear,
                                options.bit_depth, np.dtype(options.precision),
                                np.cumsum([0] + [len(m.faces) for m in meshes]))
        with writer:
            result = render_scene(scene, options, stats, meshes, sink=writer)
    stats.finish()
    return result


def write_result(output: str, result: RenderResult, options: RenderOptions) -> None:
    from cg4render.io import image

    if output.lower().endswith(".exr"):
        h, w = result.rgb.shape[:2]
        empty = result.face is None
        image.write_exr(output, result.rgb, result.alpha,
                        np.full((h, w), np.inf) if empty else result.depth,
                        np.full((h, w), -1) if empty else result.face,
                        np.full((h, w), -1) if empty else result.obj)
    else:
        image.write_png(output, result.rgb, linear=options.linear, bit_depth=options.bit_depth)
