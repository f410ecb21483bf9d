"""`cg4render check`: stress scenes under every HSR, shading and precision, measured; thorough, not fast.

For each scene: renders with each HSR algorithm present (`cg4render.hsr.available()`,
taken at run time), each shading model and both precisions, and measures what must
hold on any input: no NaN or Inf anywhere; closed meshes watertight (per pixel, as many
front-facing as back-facing fragments along the ray, with culling off; with samples
per pixel, along the ray through every sample); HSR algorithms agreeing on the visible
face; float32 close to float64. Prints two tables and exits non-zero when a NaN/Inf, a
crack, a double hit or a crash is found. Also writes the suite's large generated meshes
(never committed) when a scene needs them.
"""

from __future__ import annotations

import glob
import os
import resource
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from cg4render.errors import UserError
from cg4render.geometry.mesh import mesh_topology

SHADINGS = ("flat", "gouraud", "phong")
PRECISIONS = ("float64", "float32")
# above this many pixels, check keeps no per-pixel buffers between renders (memory):
# the float32/float64 and HSR comparisons are skipped, NaN and crack counts still run
COMPARE_MAX_PIXELS = 16 * 1024 * 1024


# ---------------------------------------------------------------------------------------
# Generated meshes (written at run time)

def write_ply(path: str, vertices: np.ndarray, faces: np.ndarray) -> None:
    """Binary little-endian PLY: float32 x, y, z; uchar count + int32 indices per face."""
    header = (f"ply\nformat binary_little_endian 1.0\ncomment cg4render stress suite\n"
              f"element vertex {len(vertices)}\nproperty float x\nproperty float y\n"
              f"property float z\nelement face {len(faces)}\n"
              f"property list uchar int vertex_indices\nend_header\n").encode("ascii")
    face_rec = np.zeros(len(faces), dtype=[("n", "u1"), ("i", "<i4", (3,))])
    face_rec["n"], face_rec["i"] = 3, faces
    tmp = path + ".tmp"
    with open(tmp, "wb") as fh:
        fh.write(header)
        fh.write(np.ascontiguousarray(vertices, "<f4").tobytes())
        fh.write(face_rec.tobytes())
    os.replace(tmp, path)


def sliver_slab(n: int = 1000, width: float = 1e-6, thickness: float = 1e-6):
    """A closed slab 1 long, n * width wide, `thickness` thick, cut into n strips along x.

    Top and bottom are n strips of two triangles each (aspect 1 / width = 1e6); the two
    end caps are n quads each (width x thickness); the long sides are one quad each.
    Returns vertices (4 (n + 1), 3) and outward counter-clockwise faces (8 n + 4, 3).
    """
    y = np.arange(n + 1) * width
    grid = np.stack(np.meshgrid([0.0, 1.0], y, [-thickness / 2, thickness / 2],
                                indexing="ij"), axis=-1)                 # (2, n+1, 2, 3)
    vertices = grid.reshape(-1, 3)
    vid = np.arange(len(vertices)).reshape(2, n + 1, 2)                  # [x, y, z]
    k = np.arange(n)

    def quads(a, b, c, d):  # counter-clockwise quad a b c d -> two triangles
        return np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])

    faces = np.concatenate([
        quads(vid[0, k, 1], vid[1, k, 1], vid[1, k + 1, 1], vid[0, k + 1, 1]),   # top (+z)
        quads(vid[0, k, 0], vid[0, k + 1, 0], vid[1, k + 1, 0], vid[1, k, 0]),   # bottom
        quads(vid[0, k, 0], vid[0, k, 1], vid[0, k + 1, 1], vid[0, k + 1, 0]),   # x = 0 cap
        quads(vid[1, k, 0], vid[1, k + 1, 0], vid[1, k + 1, 1], vid[1, k, 1]),   # x = 1 cap
        quads(vid[0, [0], 0], vid[1, [0], 0], vid[1, [0], 1], vid[0, [0], 1]),   # y = 0 side
        quads(vid[0, [n], 0], vid[0, [n], 1], vid[1, [n], 1], vid[1, [n], 0]),   # y = max side
    ])
    return vertices, faces


def sphere_1m():
    """A closed icosphere of 1,310,720 faces (8 subdivisions), radius 1."""
    from cg4render.geometry.solids import icosphere

    return icosphere(8)


GENERATED_MESHES = {"sliver_strips.ply": sliver_slab, "sphere_1m.ply": sphere_1m}


def generate_meshes(out_dir: str, names=None) -> list:
    """Write the generated meshes (all, or `names`) missing from out_dir; their paths."""
    os.makedirs(out_dir, exist_ok=True)
    written = []
    for name, make in GENERATED_MESHES.items():
        if names is not None and name not in names:
            continue
        path = os.path.join(out_dir, name)
        if not os.path.exists(path):
            write_ply(path, *make())
            written.append(path)
    return written


def ensure_generated(scene) -> list:
    """Write the large stress meshes a scene lists under `generated/` if they are missing.

    They are made at run time, never committed; only the names in GENERATED_MESHES are
    made (no script is run from the scene's folder). Returns the paths written.
    """
    written = []
    for obj in scene.objects:
        if not obj.mesh or os.path.exists(obj.mesh):
            continue
        folder, name = os.path.split(obj.mesh)
        if os.path.basename(folder) == "generated" and name in GENERATED_MESHES:
            written += generate_meshes(folder, names={name})
    return written


# ---------------------------------------------------------------------------------------
# Cracks and double hits

def section_in_view(clip_v: np.ndarray, faces: np.ndarray, near: float, far: float) -> bool:
    """True when the near or far plane cuts the closed meshes inside the view.

    Where a plane cuts a closed mesh, rays start (or end) inside it and the parity
    #front == #back fails at the pixels over the cut section. The section is bounded by
    the points where edges cross the plane; when their bounding box in NDC misses the
    view [-1, 1]^2, no pixel is affected and the parity test stays valid.

    clip_v : (v, 4) float64 clip-space vertices; faces : (f, 3) int.
    """
    a = faces.reshape(-1)
    b = np.roll(faces, -1, axis=1).reshape(-1)
    for w_plane in (near, far):
        da, db = clip_v[a, 3] - w_plane, clip_v[b, 3] - w_plane
        crossing = (np.minimum(da, db) <= 0) & (np.maximum(da, db) >= 0)
        if not crossing.any():
            continue
        pa, pb = clip_v[a[crossing]], clip_v[b[crossing]]
        dw = pb[:, 3] - pa[:, 3]
        t = np.where(dw != 0, (w_plane - pa[:, 3]) / np.where(dw != 0, dw, 1.0), 0.0)
        ndc = (pa[:, :2] + t[:, None] * (pb[:, :2] - pa[:, :2])) / w_plane     # (k, 2)
        lo, hi = ndc.min(axis=0), ndc.max(axis=0)
        if np.all(hi >= -1.0) and np.all(lo <= 1.0):
            return True
    return False


@dataclass
class Watertight:
    """Per-pixel parity of front and back fragments of the closed meshes (culling off).

    status : "ok", "no closed mesh" or "clipped" (a near/far plane opens a closed mesh,
    so parity does not hold); cracks : pixels with fewer front than back fragments;
    double : pixels with more; pixels : pixels with any fragment.
    """

    status: str
    cracks: int = 0
    double: int = 0
    pixels: int = 0

    def cell(self) -> str:
        if self.status != "ok":
            return self.status
        return f"{self.cracks}/{self.double}"


def watertight_check(scene, meshes, precision: str, max_pixels: int, closed,
                     k: int = 1) -> Watertight:
    """Count cracks and double hits of the scene's closed objects in one precision.

    Along the ray through a pixel centre, a closed surface seen from outside is entered
    as often as it is left: #front == #back fragments. A crack (a pixel centre on a
    shared edge that neither triangle covers) leaves #front < #back; a double hit
    (both cover it) leaves #front > #back. With k > 1 the rays are those of the k x k
    samples of every pixel (the sample image, as the renderer rasterises it), and the
    counts are of samples.
    """
    from cg4render.geometry.mesh import apply_affine, recentred
    from cg4render.pipeline.cull import front_facing
    from cg4render.pipeline.raster import edge_table, image_bands, rasterize_band
    from cg4render.pipeline.screen import scene_to_screen
    from cg4render.render import RenderOptions, image_size, sample_screen

    if not any(closed):
        return Watertight("no closed mesh")
    dtype = np.dtype(precision)
    width, height = image_size(scene, RenderOptions(max_pixels=max_pixels))
    scene = recentred(scene, meshes)                  # as render_scene does
    seen = scene_to_screen(scene, meshes, width, height, dtype, cull=False)
    g, camera = seen.geometry, seen.camera
    closed_face = np.asarray(closed)[g.face_object]
    clip_v = apply_affine(seen.clip_from_world, g.positions)            # (v, 4)
    if section_in_view(clip_v.astype(np.float64), g.faces[closed_face], camera.near,
                       camera.far):
        return Watertight("clipped")
    screen = sample_screen(seen.screen.take(np.flatnonzero(closed_face[seen.screen.face])), k)
    facing = front_facing(g.positions[g.faces[screen.face]], seen.eye)
    edges = edge_table(screen)
    ys = screen.xy[..., 1]
    y_lo, y_hi = ys.min(axis=1), ys.max(axis=1)
    result = Watertight("ok")
    for band in image_bands(k * width, k * height):
        # (m,) triangles whose rows can reach the band's pixel (sample) centres
        tri = np.flatnonzero((y_hi >= band.y0) & (y_lo <= band.y1))
        frags = rasterize_band(screen, edges, tri, band)
        n = band.shape[0] * band.shape[1]
        front_frag = facing[frags.tri]
        front = np.bincount(frags.pixel[front_frag], minlength=n)
        back = np.bincount(frags.pixel[~front_frag], minlength=n)
        result.cracks += int(np.count_nonzero(front < back))
        result.double += int(np.count_nonzero(front > back))
        result.pixels += int(np.count_nonzero(front + back))
    return result


# ---------------------------------------------------------------------------------------
# Depth precision: q = 1/w against z_ndc

def depth_resolution(scene, meshes, precision: str, nearer: int, farther: int) -> dict:
    """How many pixels fail to put object `nearer` in front of object `farther`.

    Rasterises the scene as the renderer does (culling on) and, at every pixel covered
    by both objects, compares each object's nearest fragment by two depth keys computed
    in `precision`: q = 1/w (what the z-buffer stores) and z_ndc = -P22 + P23 q (what a
    classic z-buffer stores, P the projection). A pixel is unresolved when the nearer
    object is not strictly in front (a tie or an inversion: z-fighting).

    Returns {"pixels": both covered, "q": unresolved by q, "z_ndc": unresolved by z_ndc}.
    """
    from cg4render.geometry.mesh import recentred
    from cg4render.pipeline.camera import perspective
    from cg4render.pipeline.raster import edge_table, image_bands, rasterize_band
    from cg4render.pipeline.screen import scene_to_screen
    from cg4render.render import RenderOptions, image_size

    dtype = np.dtype(precision)
    width, height = image_size(scene, RenderOptions())
    scene = recentred(scene, meshes)
    seen = scene_to_screen(scene, meshes, width, height, dtype, cull=True)
    g, camera, screen = seen.geometry, seen.camera, seen.screen
    proj = perspective(camera.fov, width / height, camera.near, camera.far)
    c0, c1 = dtype.type(-proj[2, 2]), dtype.type(proj[2, 3])
    edges = edge_table(screen)
    obj_of = g.face_object[screen.face]
    out = {"pixels": 0, "q": 0, "z_ndc": 0}
    for band in image_bands(width, height):
        frags = rasterize_band(screen, edges, np.arange(len(screen)), band)
        n = band.shape[0] * band.shape[1]
        obj = obj_of[frags.tri]
        q = frags.q.astype(dtype)
        z = c0 + c1 * q                                   # z_ndc, smaller is nearer
        best = {}
        for k in (nearer, farther):
            sel = obj == k
            best_q = np.full(n, -np.inf, dtype)
            np.maximum.at(best_q, frags.pixel[sel], q[sel])
            best_z = np.full(n, np.inf, dtype)
            np.minimum.at(best_z, frags.pixel[sel], z[sel])
            best[k] = (best_q, best_z)
        both = np.isfinite(best[nearer][0]) & np.isfinite(best[farther][0])
        out["pixels"] += int(both.sum())
        out["q"] += int(np.count_nonzero(both & (best[nearer][0] <= best[farther][0])))
        out["z_ndc"] += int(np.count_nonzero(both & (best[nearer][1] >= best[farther][1])))
    return out


# ---------------------------------------------------------------------------------------
# Renders

@dataclass
class Run:
    """One render's measurements (buffers dropped unless kept for comparison)."""

    hsr: str
    shade: str
    precision: str
    nonfinite: int
    seconds: float
    covered: int
    rgb: np.ndarray | None = None
    face: np.ndarray | None = None
    error: str | None = None        # an internal error (a bug): reported, the check goes on


def count_nonfinite(result) -> int:
    """NaN/Inf values the render produced: those the final guard repaired, plus any in
    the image, plus non-finite depth or barycentric-derived values at covered pixels."""
    n = int(result.stats.counts.get("non-finite pixels repaired", 0))
    n += int(np.count_nonzero(~np.isfinite(result.rgb)))
    n += int(np.count_nonzero(~np.isfinite(result.alpha)))
    if result.face is not None and result.depth is not None:
        n += int(np.count_nonzero(~np.isfinite(result.depth[result.face >= 0])))
    return n


def render_run(scene, meshes, hsr, shade, precision, max_pixels, keep, samples=None,
               aa="msaa") -> Run:
    from cg4render.render import RenderOptions, Stats, render_scene

    options = RenderOptions(hsr=hsr, shade=shade, precision=precision, max_pixels=max_pixels,
                            keep_buffers=keep, samples=samples, aa=aa)
    t0 = time.perf_counter()
    result = render_scene(scene, options, Stats(), meshes=meshes)
    seconds = time.perf_counter() - t0
    run = Run(hsr, shade, precision, count_nonfinite(result), seconds,
              int(np.count_nonzero(result.alpha)))
    if keep:
        run.rgb, run.face = result.rgb, result.face
    return run


def guarded_run(scene, meshes, hsr, shade, precision, max_pixels, keep, samples=None,
                aa="msaa") -> Run:
    """render_run, but a crash (not a UserError) becomes a failed Run, not the end."""
    try:
        return render_run(scene, meshes, hsr, shade, precision, max_pixels, keep, samples,
                          aa)
    except UserError:
        raise
    except Exception as exc:   # noqa: BLE001 - reported in the table and the exit status
        text = " ".join(str(exc).split())[:80]
        return Run(hsr, shade, precision, 0, float("nan"), 0,
                   error=f"{type(exc).__name__}: {text}")


def float32_error(a: Run, b: Run):
    """(max relative channel error, share of pixels whose visible face differs) of a vs b."""
    err = np.abs(a.rgb.astype(np.float64) - b.rgb) / np.maximum(1.0, np.abs(b.rgb))
    return float(err.max()) if err.size else 0.0, float(np.mean(a.face != b.face))


def face_agreement(a: Run, b: Run) -> float:
    """Share of the pixels covered in either run where both see the same face."""
    either = (a.face >= 0) | (b.face >= 0)
    if not either.any():
        return 1.0
    return float(np.mean(a.face[either] == b.face[either]))


def peak_rss_mb() -> float:
    """This process's peak resident set size so far, in MiB.

    Linux: VmHWM from /proc/self/status (ru_maxrss carries the parent's peak across
    fork and exec); elsewhere ru_maxrss (KiB on Linux and BSD, bytes on macOS).
    """
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / 1024.0 if sys.platform != "darwin" else peak / 1024.0 ** 2


# ---------------------------------------------------------------------------------------
# One scene

@dataclass
class SceneReport:
    name: str
    pixels: int
    triangles: int
    objects: list                        # (closed, volume) per object
    watertight: dict                     # precision -> Watertight
    runs: list = field(default_factory=list)
    rows: list = field(default_factory=list)   # table rows (dicts)
    peak_rss_mb: float = 0.0

    @property
    def nonfinite(self) -> int:
        return sum(r.nonfinite for r in self.runs)

    @property
    def failed(self) -> bool:
        leaks = any(w.status == "ok" and (w.cracks or w.double)
                    for w in self.watertight.values())
        return self.nonfinite > 0 or leaks or any(r.error for r in self.runs)


def check_scene(path: str, hsrs, shadings, precisions, max_pixels: int,
                echo=None, samples=None, aa="msaa") -> SceneReport:
    """Render one scene every way asked for and measure it.

    samples : samples per pixel (None: the scene's image.samples); aa : "msaa" or "ssaa".
    The face ids compared are those of each pixel's central sample.
    """
    from cg4render.geometry.mesh import load_object_mesh
    from cg4render.pipeline.samples import grid_side
    from cg4render.render import RenderOptions, image_size, sample_count
    from cg4render.scene import load_scene

    scene = load_scene(path)
    ensure_generated(scene)
    width, height = image_size(scene, RenderOptions(max_pixels=max_pixels))
    k = grid_side(sample_count(scene, RenderOptions(samples=samples, aa=aa)))
    meshes = [load_object_mesh(o, scene.path) for o in scene.objects]
    topology = [mesh_topology(m.vertices, m.faces) for m in meshes]
    closed = [c for c, _ in topology]
    report = SceneReport(os.path.splitext(os.path.basename(path))[0], width * height,
                         sum(len(m.faces) for m in meshes), topology, {})
    for precision in precisions:
        report.watertight[precision] = watertight_check(scene, meshes, precision,
                                                        max_pixels, closed, k)
    keep = width * height <= COMPARE_MAX_PIXELS
    reference = {}                        # (shade, precision) -> the first HSR's run
    for hsr in hsrs:
        for shade in shadings:
            runs = {p: guarded_run(scene, meshes, hsr, shade, p, max_pixels, keep, samples, aa)
                    for p in precisions}
            report.runs += runs.values()
            row = {"scene": report.name, "hsr": hsr, "shade": shade}
            for p, run in runs.items():
                row[f"nan {p}"] = "ERROR" if run.error else run.nonfinite
                row[f"s {p}"] = run.seconds
                if run.error:
                    row.setdefault("errors", []).append(f"{p}: {run.error}")
            ok = {p: r for p, r in runs.items() if not r.error}
            runs = ok
            if keep and "float32" in runs and "float64" in runs:
                row["f32 err"], row["f32 ids"] = float32_error(runs["float32"],
                                                               runs["float64"])
            for p, run in runs.items():
                first = reference.setdefault((shade, p), run)
                if keep and first is not run and p == precisions[0]:
                    row["agree"] = face_agreement(run, first)
            report.rows.append(row)
            if echo:
                echo(format_run_row(row, precisions))
            for run in runs.values():   # keep only the references' buffers
                if reference.get((shade, run.precision)) is not run:
                    run.rgb = run.face = None
    report.peak_rss_mb = peak_rss_mb()
    return report


# ---------------------------------------------------------------------------------------
# Tables

def _cell(value, fmt="{}"):
    return "-" if value is None else fmt.format(value)


def run_header(precisions) -> str:
    cols = [f"{'scene':<20}", f"{'hsr':<8}", f"{'shade':<8}"]
    cols += [f"{'NaN/Inf ' + p[-2:]:>11}" for p in precisions]
    cols += [f"{'agree':>7}", f"{'f32 err':>9}", f"{'f32 ids':>8}"]
    cols += [f"{'s ' + p[-2:]:>8}" for p in precisions]
    return " ".join(cols)


def format_run_row(row: dict, precisions) -> str:
    cols = [f"{row['scene']:<20}", f"{row['hsr']:<8}", f"{row['shade']:<8}"]
    cols += [f"{row[f'nan {p}']:>11}" for p in precisions]
    cols += [f"{_cell(row.get('agree'), '{:.4f}'):>7}",
             f"{_cell(row.get('f32 err'), '{:.1e}'):>9}",
             f"{_cell(row.get('f32 ids'), '{:.2%}'):>8}"]
    cols += [f"{row[f's {p}']:>8.3f}" for p in precisions]
    if row.get("errors"):
        cols.append("  " + "; ".join(row["errors"]))
    return " ".join(cols)


def scene_header(precisions) -> str:
    cols = [f"{'scene':<20}", f"{'pixels':>10}", f"{'triangles':>10}", f"{'closed':>7}"]
    cols += [f"{'crack/double ' + p[-2:]:>16}" for p in precisions]
    cols += [f"{'inside-out':>10}", f"{'peak RSS MiB':>13}", "  note"]
    return " ".join(cols)


def format_scene_row(rep: SceneReport, precisions) -> str:
    closed = sum(c for c, _ in rep.objects)
    inside_out = sum(c and v < 0 for c, v in rep.objects)      # closed, negative volume
    note = "inside out (volume < 0): set `flip_winding: true`" if inside_out else ""
    cols = [f"{rep.name:<20}", f"{rep.pixels:>10}", f"{rep.triangles:>10}",
            f"{f'{closed}/{len(rep.objects)}':>7}"]
    cols += [f"{rep.watertight[p].cell():>16}" for p in precisions]
    cols += [f"{inside_out:>10}", f"{rep.peak_rss_mb:>13.0f}", "  " + note]
    return " ".join(cols)


def expand_scenes(paths) -> list:
    """Scene files; a folder stands for the *.yaml files in it (sorted)."""
    out = []
    for p in paths:
        if os.path.isdir(p):
            found = sorted(glob.glob(os.path.join(p, "*.yaml")))
            if not found:
                raise UserError("folder holds no *.yaml scenes", p)
            out += found
        else:
            out.append(p)
    return out


def run_check(scenes, hsrs, shadings, precisions, max_pixels, quiet=False,
              echo=print, samples=None, aa="msaa") -> int:
    """Check every scene; print the tables with `echo`; return the exit status (0 = all
    sound). quiet : print only the per-scene table, not a line per render; samples :
    samples per pixel of every render and of the crack count (None: each scene's
    image.samples); aa : "msaa" or "ssaa"."""
    from cg4render import hsr as hsr_registry

    available = hsr_registry.available()
    hsrs = [h for h in (hsrs or available)]
    missing = [h for h in hsrs if h not in available]
    if missing:
        raise UserError(f"HSR algorithm {', '.join(missing)} is not available "
                        f"(available: {', '.join(available)})")
    progress = None if quiet else echo
    if progress:
        progress(run_header(precisions))
    reports = [check_scene(p, hsrs, shadings, precisions, max_pixels, progress, samples, aa)
               for p in expand_scenes(scenes)]
    echo("")
    echo(scene_header(precisions))
    for rep in reports:
        echo(format_scene_row(rep, precisions))
    failed = [r.name for r in reports if r.failed]
    total_nan = sum(r.nonfinite for r in reports)
    errors = sum(bool(run.error) for r in reports for run in r.runs)
    echo("")
    sampling = "" if samples is None else f" x {samples} samples per pixel" + (
        f" ({aa})" if samples > 1 else "")
    echo(f"{len(reports)} scenes, {sum(len(r.runs) for r in reports)} renders "
               f"({', '.join(hsrs)} x {', '.join(shadings)} x {', '.join(precisions)}"
               f"{sampling}): "
               f"{total_nan} NaN/Inf values; {errors} internal errors; "
               + (f"FAILED: {', '.join(failed)}" if failed else "no cracks, no double hits"))
    return 1 if failed else 0
