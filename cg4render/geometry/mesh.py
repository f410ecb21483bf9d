"""Meshes: loading (OBJ and PLY read by numpy), topology, world transforms, normals.

Faces are kept in the file's order (a polygon's triangles in its place), so a face's
row is its primitive id. Vertex normals with a crease angle are in geometry.normals.
"""

from __future__ import annotations

import math
import os

import numpy as np

from cg4render.errors import UserError
from cg4render.geometry.meshdata import Mesh
from cg4render.geometry.vector import cross_rows, dot_rows3, unit
from cg4render.kernels import kernel
from cg4render.scene import SceneObject, Transform

MESH_FORMATS = (".obj", ".ply")
MAX_MESH_BYTES = 2 * 1024 ** 3


# ---------------------------------------------------------------------------------------
# Loading

def load_object_mesh(obj: SceneObject, scene_path: str) -> Mesh:
    """The object's mesh in object space: a mesh file, or a built-in primitive."""
    if obj.primitive:
        from cg4render.geometry.primitives import make_primitive

        mesh = make_primitive(obj.primitive, obj.params)
    else:
        mesh = load_mesh_file(obj.mesh, scene_path, obj.line)
    return flipped(mesh) if obj.flip_winding else mesh


def flipped(mesh: Mesh) -> Mesh:
    """The mesh turned inside out: each face's winding reversed, its normals negated."""
    return Mesh(mesh.vertices, mesh.faces[:, ::-1].copy(),
                None if mesh.vertex_normals is None else -mesh.vertex_normals)


def load_mesh_file(path: str, scene_path: str, line: int) -> Mesh:
    """Load an OBJ or PLY file; every failure is a UserError naming the scene line."""
    def fail(message):
        raise UserError(f"mesh {_display(path, scene_path)}: {message}", scene_path, line)

    ext = os.path.splitext(path)[1].lower()
    if ext not in MESH_FORMATS:
        fail(f"unsupported format '{ext or '(none)'}' (use {' or '.join(MESH_FORMATS)})")
    if not os.path.exists(path):
        fail("file not found")
    if os.path.isdir(path):
        fail("is a folder, not a mesh file")
    if not os.access(path, os.R_OK):
        fail("file not readable (permission denied)")
    size = os.path.getsize(path)
    if size == 0:
        fail("file is empty")
    if size > MAX_MESH_BYTES:
        fail(f"file too large ({size} bytes)")
    if ext == ".obj":  # parsed and checked by numpy, in place
        from cg4render.geometry.objfast import ObjError, read_obj_file

        try:
            mesh = Mesh(*read_obj_file(path))
        except ObjError as exc:
            fail(str(exc))
        except MemoryError:
            fail("too large to load (out of memory)")
    else:
        problem = check_ply_header(path)
        if problem:
            fail(problem)
        from cg4render.geometry.ply import PlyError, read_ply_file

        try:
            mesh = Mesh(*read_ply_file(path))
        except PlyError as exc:
            fail(f"cannot be read as PLY: {exc}")
        except MemoryError:
            fail("too large to load (out of memory)")
    if not some_face_has_area(mesh.vertices, mesh.faces):
        fail(f"all {len(mesh.faces)} faces have zero area (collinear or repeated corners): "
             "nothing to draw")
    return mesh


def mesh_binade_scaled(vertices: np.ndarray) -> np.ndarray:
    """(v, 3) float64: the vertices times the one power of two that brings their largest
    |coordinate| into [0.5, 1) (unchanged if all zero or not finite); exact, as long as
    no coordinate turns subnormal."""
    v = np.asarray(vertices, np.float64)
    largest = float(np.max(np.abs(v))) if v.size else 0.0
    if 0.0 < largest < np.inf:
        v = np.ldexp(v, -np.frexp(largest)[1])
    return v


# faces tried first by some_face_has_area: any real mesh has an area among them
FIRST_FACES = 1024


def some_face_has_area(vertices: np.ndarray, faces: np.ndarray) -> bool:
    """np.any(face_areas_nonzero(vertices, faces)), settled by the first FIRST_FACES
    faces when one of them has an area, else by the rest."""
    head, rest = faces[:FIRST_FACES], faces[FIRST_FACES:]
    return bool(np.any(face_areas_nonzero(vertices, head))) or \
        bool(len(rest) and np.any(face_areas_nonzero(vertices, rest)))


def face_areas_nonzero(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(f,) bool: the face's edge cross product (b - a) x (c - a) is not exactly zero.

    On the mesh_binade_scaled vertices: the product neither overflows nor, for any mesh
    the extent limits let through, underflows.
    """
    v = mesh_binade_scaled(vertices)
    a, b, c = (np.take(v, faces[:, k], axis=0) for k in range(3))        # (f, 3) each
    return np.any(cross_rows(b - a, c - a) != 0, axis=1)


def check_ply_header(path: str) -> str | None:
    """Refuse a PLY whose header claims more elements than the file can hold."""
    size = os.path.getsize(path)
    with open(path, "rb") as fh:
        head = fh.read(64 * 1024)
    if not head.startswith(b"ply"):
        return "not a PLY file (no 'ply' magic at the start)"
    end = head.find(b"end_header")
    if end < 0:
        return "PLY header has no end_header (truncated or not a PLY file)"
    elements = [line.split()[1] for line in head[:end].split(b"\n")
                if line.startswith(b"element ") and len(line.split()) == 3]
    if b"face" not in elements and b"tristrips" in elements:
        return "PLY holds triangle strips (element tristrips), which are not read: " \
               "convert them to faces"
    for raw in head[:end].split(b"\n"):
        parts = raw.split()
        if len(parts) == 3 and parts[0] == b"element":
            try:
                count = int(parts[2])
            except ValueError:
                return f"PLY header: bad element count {parts[2][:20]!r}"
            if count < 0 or count > size:  # every element takes at least one byte
                return (f"PLY header claims {count} {parts[1].decode(errors='replace')} "
                        f"elements, more than a {size}-byte file can hold")
    return None


def _display(path: str, scene_path: str) -> str:
    try:
        return os.path.relpath(path, os.path.dirname(os.path.abspath(scene_path)))
    except ValueError:
        return path


# ---------------------------------------------------------------------------------------
# Topology

def mesh_topology(vertices: np.ndarray, faces: np.ndarray):
    """(closed, signed_volume) of a triangle mesh (mesh_closed, signed_volume).

    The signed volume is sum a . (b x c) / 6 over faces: negative for a mesh wound
    inside out. vertices : (v, 3) float; faces : (f, 3) int.
    """
    v = np.asarray(vertices, np.float64)
    return mesh_closed(v, faces), signed_volume(v, faces)


def mesh_closed(vertices: np.ndarray, faces: np.ndarray) -> bool:
    """Whether a triangle mesh is closed: after welding coincident positions and dropping
    zero-area faces, every directed edge (a, b) occurs exactly once and its reverse
    (b, a) exactly once (a closed, consistently oriented 2-manifold).

    vertices : (v, 3) float; faces : (f, 3) int.
    """
    if len(faces) == 0:
        return False
    v = np.asarray(vertices, np.float64)
    position = coincident_groups(v)
    n = int(position.max()) + 1
    compiled = kernel("topology")
    if compiled is not None and n < 1 << 31:   # keys 2 n^2 within int64
        return compiled_closed(compiled, position, faces, v, n)
    welded = position[faces]                                            # (f, 3)
    keep = face_has_area(v, faces) & (welded[:, 0] != welded[:, 1]) & \
        (welded[:, 1] != welded[:, 2]) & (welded[:, 2] != welded[:, 0])
    welded = welded[keep]
    return len(welded) > 0 and edges_paired(welded, n)


def compiled_closed(compiled, position: np.ndarray, faces: np.ndarray, v: np.ndarray,
                    n: int) -> bool:
    """mesh_closed by the kernel `topology`: the keys of edges_paired written in one pass
    over the faces (those face_has_area and the welding keep), sorted by numpy, checked
    in one pass."""
    keys = np.empty(3 * len(faces), np.int64)
    m = compiled.edge_keys(np.ascontiguousarray(position, np.int64),
                           np.ascontiguousarray(faces, np.int64), np.ascontiguousarray(v),
                           n, keys)
    if m == 0:
        return False
    keys = keys[:m]
    keys.sort()
    return bool(compiled.keys_paired(keys))


# faces whose corners face_has_area gathers at once: (k, 3, 3) float64 stays in cache
AREA_ROWS = 1 << 15


def face_has_area(v: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(f,) bool: (b - a) x (c - a) != 0, computed a block of faces at a time."""
    out = np.empty(len(faces), bool)
    for start in range(0, len(faces), AREA_ROWS):
        a, b, c = (np.take(v, faces[start:start + AREA_ROWS, k], axis=0) for k in range(3))
        out[start:start + AREA_ROWS] = cross_rows(b - a, c - a).any(axis=1)
    return out


def edges_paired(welded: np.ndarray, n: int) -> bool:
    """Whether each directed edge a -> b of the faces (m, 3) of ids < n occurs once and
    its reverse b -> a once, by one sort of one key per edge.

    The key is 2 (lo n + hi) + [a < b], lo and hi the smaller and larger id: the
    undirected edge, and which way it runs. Paired edges sort into runs (2k, 2k + 1),
    each undirected edge exactly twice, once each way, and no key twice.
    """
    a = welded.reshape(-1)
    b = np.roll(welded, -1, axis=1).reshape(-1)                         # (3m,) edge a -> b
    if n >= 1 << 31:                     # 2 n^2 would overflow int64: two sorts instead
        edges = np.sort(a * n + b)
        return bool(not np.any(edges[1:] == edges[:-1]) and
                    np.array_equal(edges, np.sort(b * n + a)))
    key = (np.minimum(a, b) * n + np.maximum(a, b)) * 2 + (a < b)
    key.sort()
    first, second = key[0::2], key[1::2]
    return bool(len(key) % 2 == 0 and not np.any(first & 1) and
                np.array_equal(second, first + 1) and np.all(first[1:] > second[:-1]))


def signed_volume(vertices: np.ndarray, faces: np.ndarray) -> float:
    """V = sum a . (b x c) / 6 over the faces (a, b, c): the divergence theorem."""
    v = np.asarray(vertices, np.float64)
    compiled = kernel("mesh")
    if compiled is None:
        a, b, c = (np.take(v, faces[:, k], axis=0) for k in range(3))    # (f, 3) each
        terms = dot_rows3(a, cross_rows(b, c))
    else:                          # the same terms, read through the face indices
        terms = np.empty(len(faces))
        compiled.volume_terms(np.ascontiguousarray(v), np.ascontiguousarray(faces, np.int64),
                              terms)
    return float(terms.sum() / 6.0)


def inside_out(mesh: Mesh) -> bool:
    """True for a closed mesh of negative signed volume (its faces wound inward).

    On the mesh_binade_scaled vertices: the sign of the volume is kept, but a . (b x c)
    cannot overflow (a mesh 1e308 across is then refused by the extent check, in one line).
    """
    v = mesh_binade_scaled(mesh.vertices)
    return signed_volume(v, mesh.faces) < 0 and mesh_closed(v, mesh.faces)


# built-in primitives whose ideal smooth surface has a closed-form normal
SMOOTH_PRIMITIVES = ("icosphere", "cylinder", "torus")


# Newton steps along the view ray onto an ideal surface (from a point on its
# tessellation, within a fraction of a triangle of it: quadratic convergence)
IDEAL_NEWTON_STEPS = 8


def implicit_surface(name: str, params: dict, p: np.ndarray):
    """(f, grad f) of the primitive's ideal surface f(P) = 0 at object-space points (m, 3).

    icosphere: |P|^2 - r^2; cylinder side (axis z): x^2 + y^2 - r^2; torus (axis z):
    (|(x, y)| - R)^2 + z^2 - r^2, R and r the major and minor radii.
    """
    if name == "icosphere":
        return np.einsum("mi,mi->m", p, p) - params["radius"] ** 2, 2.0 * p
    if name == "cylinder":
        grad = 2.0 * p
        grad[:, 2] = 0.0
        return p[:, 0] ** 2 + p[:, 1] ** 2 - params["radius"] ** 2, grad
    if name == "torus":
        rho = np.hypot(p[:, 0], p[:, 1])
        ring = rho - params["major_radius"]
        scale = 2.0 * ring / np.where(rho > 0, rho, 1.0)
        grad = np.stack([scale * p[:, 0], scale * p[:, 1], 2.0 * p[:, 2]], axis=1)
        return ring ** 2 + p[:, 2] ** 2 - params["minor_radius"] ** 2, grad
    raise ValueError(f"no ideal surface for primitive {name!r}")


def ideal_surface(name: str, params: dict, points: np.ndarray, directions: np.ndarray,
                  face_normal: np.ndarray):
    """Where the view rays through points of a tessellated primitive meet its ideal surface.

    points : (m, 3) object-space points on the mesh; directions : (m, 3) the view rays'
    object-space directions; face_normal : (m, 3) their faces' object-space normals (the
    cylinder's flat caps keep their own points and normals).
    Returns ((m, 3) points, (m, 3) unit outward normals grad f / |grad f|), by Newton's
    method on t in f(P + t d) = 0 from t = 0; where it does not converge (a ray grazing
    the ideal surface) the mesh point and face normal are kept.
    """
    t = np.zeros(len(points))
    for _ in range(IDEAL_NEWTON_STEPS):
        f, grad = implicit_surface(name, params, points + t[:, None] * directions)
        slope = np.einsum("mi,mi->m", grad, directions)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = t - np.where(slope != 0, f / slope, 0.0)
    hit = points + t[:, None] * directions
    f, grad = implicit_surface(name, params, hit)
    size = np.abs(implicit_surface(name, params, points)[0]) + 1e-12
    ok = np.isfinite(t) & (np.abs(f) <= 1e-6 * (1.0 + size))
    if name == "cylinder":
        ok &= np.abs(face_normal[:, 2]) <= 0.5 * np.linalg.norm(face_normal, axis=1)
    return (np.where(ok[:, None], hit, points),
            np.where(ok[:, None], unit(grad), unit(face_normal)))


# ---------------------------------------------------------------------------------------
# Transforms

def rotation_xyz(degrees) -> np.ndarray:
    """(3, 3) rotation about x, then y, then z (degrees): R = Rz @ Ry @ Rx."""
    ax, ay, az = (math.radians(a) for a in degrees)
    cx, sx, cy, sy, cz, sz = (math.cos(ax), math.sin(ax), math.cos(ay), math.sin(ay),
                              math.cos(az), math.sin(az))
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rz @ ry @ rx


def world_from_object(t: Transform) -> np.ndarray:
    """(4, 4) affine matrix: scale, then rotate (x, y, z), then translate."""
    m = np.eye(4)
    m[:3, :3] = rotation_xyz(t.rotate) * np.asarray(t.scale)[None, :]
    m[:3, 3] = t.translate
    return m


def apply_affine(m: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Apply a (4, 4) affine or projective matrix to (n, 3) points -> (n, 4).

    Written out column by column (not a BLAS matmul) so the same vertex always maps to
    the same bits, whatever the array's length or alignment: shared edges stay shared.
    """
    compiled = kernel("mesh", points)
    if compiled is not None:
        out = np.empty((len(points), 4), points.dtype)
        compiled.apply_affine(np.ascontiguousarray(m, points.dtype),
                              np.ascontiguousarray(points), out)
        return out
    x, y, z = points[:, 0], points[:, 1], points[:, 2]
    m = m.astype(points.dtype)
    return np.stack([x * m[i, 0] + y * m[i, 1] + z * m[i, 2] + m[i, 3] for i in range(4)],
                    axis=1)


def affine_points_into(m: np.ndarray, points: np.ndarray, out: np.ndarray) -> None:
    """out (n, 3) = apply_affine(m, points)[:, :3], the same bits: an affine (4, 4) m
    applied to points (n, 3), written into out (C-contiguous rows, points' dtype)."""
    compiled = kernel("mesh", points, out)
    if compiled is not None and out.flags.c_contiguous:
        compiled.apply_affine(np.ascontiguousarray(m, points.dtype),
                              np.ascontiguousarray(points), out)
    else:
        out[...] = apply_affine(m, points)[:, :3]


# the largest coordinate (from the scene's centre) each precision renders without
# overflow: |e1 x e2|^2 in the face normals is a product of four (L^4 < max float)
MAX_EXTENT = {"float32": 1e9, "float64": 1e75}
# the smallest: culling's V . N is a product of three lengths, which must stay well above
# the smallest normal number (float32 1.2e-38: a bunny of reach 1e-13 renders, 1e-14 is
# lost; float64 2.2e-308: 1e-101 renders, 1e-131 is lost), ten times or more inside
MIN_EXTENT = {"float32": 1e-12, "float64": 1e-75}


def points_box(points: np.ndarray) -> np.ndarray:
    """(2, 3) rows (min, max) of points (n >= 1, 3): np.min and np.max over the rows, by
    the compiled kernel `mesh` wherever its answer is theirs (no NaN, no zero bound)."""
    compiled = kernel("mesh", points)
    if compiled is not None:
        box = np.empty((2, 3), points.dtype)
        if compiled.bounding_box(np.ascontiguousarray(points), box):
            return box
    return np.stack([points.min(axis=0), points.max(axis=0)])


def vertex_boxes(meshes) -> list:
    """Per mesh, the (2, 3) float rows (min, max) of its vertices, or None for a mesh of
    none: the object-space boxes world_bounds transforms (one pass per mesh and render)."""
    return [points_box(m.vertices) if len(m.vertices) else None for m in meshes]


def world_bounds(scene, meshes, boxes=None):
    """(lo, hi) float64 (3,) corners of the box around every object in world space.

    boxes : the meshes' vertex_boxes, if at hand.
    """
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    for obj, box in zip(scene.objects, vertex_boxes(meshes) if boxes is None else boxes):
        if box is None:
            continue
        corners = np.stack(np.meshgrid(box[:, 0], box[:, 1], box[:, 2]), -1).reshape(-1, 3)
        with np.errstate(over="ignore", invalid="ignore"):
            world = apply_affine(world_from_object(obj.transform), corners)[:, :3]  # (8, 3)
        lo, hi = np.minimum(lo, world.min(axis=0)), np.maximum(hi, world.max(axis=0))
    return lo, hi


def check_extent(scene, meshes, precision: str, boxes=None) -> None:
    """UserError if the (recentred) scene reaches farther, or less far, than `precision`
    can render (boxes: the meshes' vertex_boxes, if at hand).

    Beyond MAX_EXTENT the products in normals and culling overflow to inf and NaN;
    below MIN_EXTENT (all of the scene, camera included, that small) they underflow
    to zero and the image would be empty.
    """
    from cg4render.errors import UserError

    boxes = vertex_boxes(meshes) if boxes is None else boxes
    reach = [float(np.max(np.abs(world_bounds(replace_objects(scene, [o]), [m], [box]))))
             if box is not None else 0.0 for o, m, box in zip(scene.objects, meshes, boxes)]
    line = scene.objects[int(np.nanargmax(reach))].line if reach else None
    if scene.camera is not None:
        camera = float(np.max(np.abs([scene.camera.eye, scene.camera.look_at])))
        if not camera <= max(reach):
            reach.append(camera)
            line = None
    extent = max(reach)
    limit = MAX_EXTENT.get(precision, MAX_EXTENT["float64"])
    if not extent <= limit:   # also catches NaN
        hint = ": use --precision float64" if precision == "float32" else \
            ": scale the scene down"
        raise UserError(f"the scene reaches {extent:.3g} units from its centre, beyond "
                        f"the {limit:.0e} that {precision} renders without overflow{hint}",
                        scene.path, line or None)
    smallest = MIN_EXTENT.get(precision, MIN_EXTENT["float64"])
    if 0.0 < extent < smallest:
        hint = ": use --precision float64" if precision == "float32" else \
            ": scale the scene up"
        raise UserError(f"the scene reaches only {extent:.3g} units from its centre, below "
                        f"the {smallest:.0e} that {precision} renders without underflow{hint}",
                        scene.path, line or None)


# the narrowest field of view (degrees) each precision renders right: pixel coordinates
# grow as 1 / tan(fov / 2) and rounding in the camera transform grows with them
# (float32: 1e-9 renders, 1e-12 does not; float64: 1e-16 renders, 1e-20 does not)
MIN_FOV = {"float32": 1e-8, "float64": 1e-15}


def check_precision_limits(scene, precision: str) -> None:
    """UserError if a camera or material value is beyond what `precision` renders.

    The camera's fov must be at least MIN_FOV; a nonzero shininess must be at least
    the precision's smallest normal number, or the cast makes it 0 and x^0 = 1 turns
    the specular highlight on where R . V <= 0.
    """
    from cg4render.errors import UserError

    if scene.camera is not None and scene.camera.fov < MIN_FOV[precision]:
        raise UserError(f"camera.fov {scene.camera.fov:.3g} is below the {MIN_FOV[precision]:g} "
                        f"degrees that {precision} renders"
                        + (": use --precision float64" if precision == "float32" else ""),
                        scene.path)
    tiny = float(np.finfo(precision).tiny)
    for obj in scene.objects:
        if 0.0 < obj.material.shininess < tiny:
            raise UserError(f"shininess {obj.material.shininess:.3g} is below the {tiny:.3g} "
                            f"that {precision} holds (use 0, or at least {tiny:.3g})",
                            scene.path, obj.line or None)


def replace_objects(scene, objects):
    """The scene with another list of objects (a frozen dataclass copy)."""
    from dataclasses import replace

    return replace(scene, objects=tuple(objects))


def recentred(scene, meshes, boxes=None):
    """The same scene moved so that its objects' bounds are centred on the origin.

    Rendering is invariant under a translation of everything (objects, camera, lights),
    but float32 is not: a mesh 1e6 units from the origin keeps only ~0.06 of resolution
    in world coordinates, and the camera transform then cancels 1e6 against 1e6. The
    offset is taken off in float64, in each object's translation (t - origin is exact
    for t near the origin), before anything is cast to the core's precision. Scenes whose
    bounds already contain the origin are returned unchanged (same bits as before).

    meshes : the objects' Mesh, in scene order; boxes : their vertex_boxes, if at hand.
    """
    from dataclasses import replace

    lo, hi = world_bounds(scene, meshes, boxes)
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        return scene                          # no vertices at all: nothing to move
    centre = lo / 2.0 + hi / 2.0              # halves first: no overflow near the limits
    half = hi / 2.0 - lo / 2.0
    # |centre| <= radius (the bounds hold the origin), on vectors scaled to a largest
    # component of 1 so the squares cannot overflow
    scale = max(float(np.max(np.abs(centre))), float(np.max(np.abs(half))))
    if scale == 0.0 or np.sum((centre / scale) ** 2) <= np.sum((half / scale) ** 2):
        return scene

    def moved(point):
        return tuple(float(v) for v in np.subtract(point, centre))

    objects = tuple(replace(o, transform=replace(o.transform, translate=moved(
        o.transform.translate))) for o in scene.objects)
    camera = None if scene.camera is None else replace(
        scene.camera, eye=moved(scene.camera.eye), look_at=moved(scene.camera.look_at))
    lights = tuple(replace(l, position=moved(l.position)) if l.type in ("point", "spot")
                   else l for l in scene.lights)
    return replace(scene, objects=objects, camera=camera, lights=lights)


# ---------------------------------------------------------------------------------------
# Normals

# a face whose |e1 x e2| is within this many ulps of |e1| |e2| (sin of its angle ~ 0)
# is degenerate: rounding, not geometry, set its normal's direction
DEGENERATE_SIN_ULPS = 4


def face_normals(corners: np.ndarray) -> np.ndarray:
    """Unit face normals N = (b - a) x (c - a) / |...|.

    Each edge is first scaled by a power of two to a largest component in [0.5, 1):
    exact, so the normal has the same bits as without scaling, but neither the cross
    product nor its squared length can underflow (a 1e-9 mesh in float32) or overflow.

    corners : (f, 3, 3) float, the three corners of each face.
    Returns (f, 3); zero for zero-area faces, and for faces whose corners are collinear
    up to rounding (see nondegenerate).
    """
    e1 = binade_scaled(corners[:, 1] - corners[:, 0])
    e2 = binade_scaled(corners[:, 2] - corners[:, 0])
    cross = cross_rows(e1, e2)
    length = np.sqrt(dot_rows3(cross, cross))
    keep = nondegenerate(length, e1, e2)
    # N / |N| where kept (unit() of the kept cross products, the same bits), 0 elsewhere
    cross /= np.where(keep, length, 1.0)[:, None]
    cross[~keep] = 0.0
    return cross


def mesh_face_normals(positions: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """face_normals of the faces (f, 3) int of positions (v, 3) float: (f, 3).

    The compiled kernel `normals` when built (no (f, 3, 3) gather), else numpy; both give
    the same bytes.
    """
    compiled = kernel("normals", positions)
    if compiled is None:
        return face_normals(np.take(positions, faces, axis=0))
    out = np.empty((len(faces), 3), positions.dtype)
    tol = DEGENERATE_SIN_ULPS * np.finfo(positions.dtype).eps
    compiled.face_normals(np.ascontiguousarray(positions),
                          np.ascontiguousarray(faces, np.int64), tol, out)
    return out


def binade_scaled(v: np.ndarray) -> np.ndarray:
    """(n, 3) rows times 2^-k, k the binary exponent of the row's largest |component|
    (rows of zeros, inf or NaN unchanged); exact wherever no component turns subnormal.
    `v` is scaled in place and returned."""
    magnitude = np.abs(v)
    largest = np.maximum(np.maximum(magnitude[:, 0], magnitude[:, 1]), magnitude[:, 2])
    _, exponent = np.frexp(largest)
    np.negative(exponent, out=exponent)
    return np.ldexp(v, exponent[:, None], out=v)


def nondegenerate(length: np.ndarray, e1: np.ndarray, e2: np.ndarray) -> np.ndarray:
    """(f,) bool: False where the corners are collinear up to rounding.

    |e1 x e2| <= DEGENERATE_SIN_ULPS eps |e1| |e2|: normalising such a cross product
    would give a unit vector in a random direction, which then pollutes the averaged
    vertex normals of the face's corners (and differs between float32 and float64).

    length : (f,) |e1 x e2|; e1, e2 : (f, 3) the edges b - a and c - a.
    """
    size = np.sqrt(dot_rows3(e1, e1)) * np.sqrt(dot_rows3(e2, e2))
    tol = DEGENERATE_SIN_ULPS * np.finfo(e1.dtype).eps
    return length > tol * size


def position_hash(u: np.ndarray) -> np.ndarray:
    """(v,) uint64 hash of (v, 3) uint64 coordinate bits, mixed coordinate after coordinate.

    Multiply-xorshift rounds (as in splitmix64), so mirror images do not collide: a
    hash of independent products, u0 c0 ^ u1 c1 ^ u2 c2, is blind to flipping the sign
    bits of two coordinates, and symmetric meshes (an icosphere) are full of such pairs.
    """
    h = np.zeros(len(u), np.uint64)
    for axis, c in enumerate((0x9E3779B97F4A7C15, 0xC2B2AE3D27D4EB4F, 0x165667B19E3779F9)):
        h += u[:, axis]
        h *= np.uint64(c)
        h ^= h >> np.uint64(31)
    return h


def coincident_groups(vertices: np.ndarray) -> np.ndarray:
    """(v,) int64 group id per vertex, equal exactly where the positions are equal.

    A lexicographic sort of the coordinates' bit patterns (with -0.0 folded into +0.0,
    so the groups are those of float equality): several times faster than
    np.unique(axis=0), and the same partition.
    """
    group = shared_position_groups(vertices)
    return np.arange(len(vertices), dtype=np.int64) if group is None else group


def shared_position_groups(vertices: np.ndarray) -> np.ndarray | None:
    """coincident_groups of (v, 3) vertices, or None where every position is distinct
    (the groups are then arange(v))."""
    if len(vertices) == 0:
        return np.zeros(0, np.int64)
    compiled = kernel("normals", vertices)
    if compiled is None:
        bits = coordinate_bits(vertices)
        hashes = position_hash(bits.astype(np.uint64))
    else:
        hashes = np.empty(len(vertices), np.uint64)
        compiled.position_hashes(np.ascontiguousarray(vertices), hashes)
    # equal positions have equal hashes, so all-distinct hashes mean all-distinct
    # positions (the common case, settled with one sort of one key)
    key = np.sort(hashes)
    if not (compiled.has_repeats(key) if compiled is not None else
            (key[1:] == key[:-1]).any()):
        return None
    if compiled is not None:
        return compiled_position_groups(compiled, np.ascontiguousarray(vertices), hashes)
    group = groups_by_hash(bits, hashes)
    return group if group is not None else groups_by_lexsort(bits)


def compiled_position_groups(compiled, vertices: np.ndarray, hashes: np.ndarray
                             ) -> np.ndarray:
    """groups_by_lexsort's ids of the vertices (v, 3), with their hashes (v,): the
    kernel's table groups them in one pass (equal coordinate bits, whatever the hashes),
    numbered by first occurrence; each position's first vertex gives its rank."""
    n = len(vertices)
    table_bits = max(2 * n - 1, 1).bit_length()
    table = np.full(1 << table_bits, -1, np.int64)
    group, first = np.empty(n, np.int64), np.empty(n, np.int64)
    k = compiled.hash_groups(vertices, hashes, table, 64 - table_bits, group, first)
    rank = lexicographic_ranks(coordinate_bits(np.take(vertices, first[:k], axis=0)))
    return np.take(rank, group)


def lexicographic_ranks(rows: np.ndarray) -> np.ndarray:
    """(k,) int64 rank of each of k distinct rows (k, 3) of integers in lexicographic
    order (np.lexsort's, column 0 first). Up to 2^21 rows, by one argsort of a key made
    of each column's dense rank (lexicographic in the ranks, and no overflow, as
    k^3 < 2^63): a third of lexsort's three stable sorts."""
    k = len(rows)
    if k < 1 << 21:
        dense = [np.unique(rows[:, c], return_inverse=True)[1].reshape(-1) for c in range(3)]
        key = (dense[0] * (int(dense[1].max()) + 1) + dense[1]) * (int(dense[2].max()) + 1)
        key += dense[2]
        order = np.argsort(key)
    else:
        order = np.lexsort((rows[:, 2], rows[:, 1], rows[:, 0]))
    rank = np.empty(k, np.int64)
    rank[order] = np.arange(k)
    return rank


def groups_by_lexsort(bits: np.ndarray) -> np.ndarray:
    """(v,) int64 group ids of the (v, 3) coordinate bits: each position's rank in the
    lexicographic order of the distinct positions (by one lexsort of every vertex)."""
    order = np.lexsort((bits[:, 2], bits[:, 1], bits[:, 0]))
    ranked = bits[order]
    starts = np.empty(len(ranked), dtype=bool)
    starts[0] = True
    starts[1:] = (ranked[1:] != ranked[:-1]).any(axis=1)
    group = np.empty(len(ranked), dtype=np.int64)
    group[order] = np.cumsum(starts) - 1
    return group


def groups_by_hash(bits: np.ndarray, hashes: np.ndarray) -> np.ndarray | None:
    """groups_by_lexsort, the same ids, from the positions' hashes (v,): one argsort of
    the hashes gathers each position's vertices into a run, and only the runs' first
    vertices (one per position) are ranked by a lexsort. None where two positions share
    a hash (a run holds two positions): groups_by_lexsort decides then."""
    order = np.argsort(hashes)
    ranked = np.take(bits, order, axis=0)                       # (v, 3) in hash order
    starts = np.empty(len(order), dtype=bool)
    starts[0] = True
    sorted_hashes = np.take(hashes, order)
    np.not_equal(sorted_hashes[1:], sorted_hashes[:-1], out=starts[1:])
    inside = np.flatnonzero(~starts)  # a vertex whose hash is its predecessor's
    if (np.take(ranked, inside, axis=0) != np.take(ranked, inside - 1, axis=0)).any():
        return None
    rank = lexicographic_ranks(ranked[starts])                  # one row per position
    group = np.empty(len(order), dtype=np.int64)
    group[order] = rank[np.cumsum(starts) - 1]
    return group


def coordinate_bits(vertices: np.ndarray) -> np.ndarray:
    """(v, 3) int64 or int32 bit patterns of the coordinates, -0.0 folded into +0.0."""
    return np.ascontiguousarray(vertices + 0.0).view(
        np.int64 if vertices.itemsize == 8 else np.int32).reshape(-1, 3)
