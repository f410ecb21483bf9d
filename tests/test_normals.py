"""Vertex normals with a crease angle: known answers, the plain average, and renders.

With ks = 0 and one directional light the colour of a point depends on its normal only,
so a surface whose shading normal is its face normal renders in Phong and Gouraud to the
same pixels as flat shading: that is what "sharp" means, checked pixel for pixel.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from conftest import MESHES, render_text

from cg4render.geometry.mesh import coincident_groups, face_normals, load_mesh_file
from cg4render.geometry.normals import (
    connected_labels,
    corner_groups,
    crease_normals,
    fan_labels,
    fans_are_walks,
    joined_corners,
    shared_edges,
    smooth_edges,
    twin_slots,
    unique_inverse,
)
from cg4render.geometry.primitives import make_primitive, plane
from cg4render.geometry.vector import unit
from cg4render.render import RenderOptions, render_scene
from cg4render.scene import load_scene


@pytest.fixture(autouse=True, params=["compiled", "numpy"])
def kernels_mode(request, monkeypatch):
    """Every test here runs on the compiled kernels and on the numpy reference."""
    monkeypatch.setenv("CG4RENDER_KERNELS", request.param)
    return request.param


def hinge(angle_degrees: float):
    """Two triangles on the edge (0,0,0)-(1,0,0), their normals `angle` degrees apart.

    Face 0 lies in z = 0 (normal +z); face 1 is face 0's mirror image across the edge,
    turned up by the angle about the x axis. Vertices 0 and 1 are shared.
    """
    a = math.radians(angle_degrees)
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0.5, 1, 0],
                         [0.5, -math.cos(a), math.sin(a)]], np.float64)
    faces = np.array([[0, 1, 2], [1, 0, 3]], np.int64)
    return vertices, faces


@pytest.mark.parametrize("angle", [30.0, 59.0, 61.0, 90.0])
def test_hinge_is_smooth_below_the_crease_angle_and_sharp_above(angle):
    vertices, faces = hinge(angle)
    fn = face_normals(vertices[faces])
    a = math.radians(angle)
    assert np.allclose(fn, [[0, 0, 1], [0, math.sin(a), math.cos(a)]])   # angle apart
    s = crease_normals(vertices, faces, fn, 60.0)
    corner_n = s.normals[s.corners]                                       # (2, 3, 3)
    # the unshared corners keep their face's normal either way
    assert np.allclose(corner_n[0, 2], fn[0]) and np.allclose(corner_n[1, 2], fn[1])
    if angle <= 60.0:
        half = np.array([0, math.sin(a / 2), math.cos(a / 2)])          # unit(n0 + n1)
        for f, k in [(0, 0), (0, 1), (1, 0), (1, 1)]:
            assert np.allclose(corner_n[f, k], half)
        assert len(s.normals) == 4
    else:
        assert np.allclose(corner_n[0, :2], fn[0]) and np.allclose(corner_n[1, :2], fn[1])
        assert len(s.normals) == 6                   # vertices 0 and 1 split in two
        assert sorted(s.vertex.tolist()) == [0, 0, 1, 1, 2, 3]


def plain_average(vertices, faces, face_n):
    """The oracle: N_v = sum N_i / |sum N_i| over every face at each welded position."""
    position = coincident_groups(vertices)
    n = int(position.max()) + 1
    corner = position[faces].reshape(-1)                                  # (3f,)
    summed = np.stack([np.bincount(corner, weights=np.repeat(face_n[:, a], 3), minlength=n)
                       for a in range(3)], axis=1)
    return unit(summed)[position]


def test_at_180_degrees_it_is_the_plain_average_to_the_bit():
    """Welded seams included: the bunny's normals equal mesh.vertex_normals exactly."""
    m = load_mesh_file(f"{MESHES}/bunny.obj", "scene.yaml", 0)
    fn = face_normals(m.vertices[m.faces])
    s = crease_normals(m.vertices, m.faces, fn, 180.0)
    assert s.corners is m.faces or np.array_equal(s.corners, m.faces)
    assert np.array_equal(s.normals[m.faces], plain_average(m.vertices, m.faces, fn)[m.faces])


def test_a_seam_in_the_vertex_list_does_not_crease():
    """A split vertex list (each face its own corners) is welded by position first."""
    vertices, faces = hinge(30.0)
    loose = vertices[faces].reshape(-1, 3)
    loose_faces = np.arange(6).reshape(2, 3)
    fn = face_normals(loose[loose_faces])
    welded = crease_normals(vertices, faces, fn, 60.0)
    split = crease_normals(loose, loose_faces, fn, 60.0)
    assert np.allclose(split.normals[split.corners], welded.normals[welded.corners])


def test_connected_labels_agree_with_a_union_find_oracle():
    rng = np.random.default_rng(7)
    n = 500
    a, b = rng.integers(0, n, 400), rng.integers(0, n, 400)
    parent = list(range(n))

    def root(i):
        while parent[i] != i:
            i = parent[i]
        return i

    for i, j in zip(a.tolist(), b.tolist()):
        parent[root(i)] = root(j)
    oracle = np.array([root(i) for i in range(n)])
    label = connected_labels(n, a, b)
    # the same partition: equal labels exactly where the oracle's roots are equal
    assert np.array_equal(label[:, None] == label[None, :], oracle[:, None] == oracle[None, :])


def walk_and_graph_labels(vertices, faces, angle):
    """The fan walks' labels and the general components' labels of one mesh's corners."""
    fn = face_normals(vertices[faces])
    corner_position = coincident_groups(vertices)[faces]
    e1, e2 = smooth_edges(*shared_edges(corner_position), fn, angle)
    general = connected_labels(corner_position.size, *joined_corners(corner_position, e1, e2))
    walks = fans_are_walks(corner_position, e1, e2)
    return walks, (fan_labels(corner_position, e1, e2) if walks else None), general


@pytest.mark.parametrize("name", ["bunny.obj", "teapot.obj", "spot.obj", "bracket.obj"])
@pytest.mark.parametrize("angle", [180.0, 60.0, 20.0, 0.0])
def test_fan_walks_find_the_components_the_general_graph_finds(name, angle):
    """Closed, open (the bunny's holes) and creased meshes: the pointer-doubling walks
    around each position label every corner as connected_labels does (lowest corner)."""
    m = load_mesh_file(f"{MESHES}/{name}", "scene.yaml", 0)
    walks, label, general = walk_and_graph_labels(m.vertices, m.faces, angle)
    assert walks
    assert np.array_equal(label, general)


def test_meshes_that_are_not_walks_take_the_general_graph():
    """An edge of three faces, or a neighbour wound the other way, is not a walk."""
    vertices, faces = hinge(30.0)
    fin = np.vstack([vertices, [[0.5, 0.0, 1.0]]])
    three = np.vstack([faces, [[0, 1, 4]]])                    # edge 0-1 in three faces
    assert not walk_and_graph_labels(fin, three, 180.0)[0]
    flipped = np.array([[0, 1, 2], [0, 1, 3]])                 # face 1 wound against face 0
    assert not walk_and_graph_labels(vertices, flipped, 180.0)[0]
    assert walk_and_graph_labels(vertices, faces, 180.0)[0]
    # either way the hinge's shared corners are one group per end
    for v, f in ((vertices, flipped), (fin, three)):
        s = crease_normals(v, f, face_normals(v[f]), 180.0)
        assert len(s.normals) == len(v)


def general_groups(corner_position, face_n, angle):
    """The oracle: the ranked components of the general corner graph over shared_edges."""
    e1, e2 = smooth_edges(*shared_edges(corner_position), face_n, angle)
    n = corner_position.size
    label = connected_labels(n, *joined_corners(corner_position, e1, e2))
    return (np.cumsum(label == np.arange(n)) - 1)[label]


def unordered_pairs(e1, e2):
    return np.unique(np.stack([np.minimum(e1, e2), np.maximum(e1, e2)], axis=1), axis=0)


@pytest.mark.parametrize("name, closed", [("armadillo.obj", True), ("nefertiti.obj", True),
                                          ("spot.obj", True), ("bracket.obj", True),
                                          ("bunny.obj", False), ("teapot.obj", False)])
@pytest.mark.parametrize("angle", [180.0, 60.0, 0.0])
def test_closed_meshes_pair_twin_slots_and_group_as_the_general_graph(name, closed, angle):
    """A closed mesh wound alike pairs each slot with its twin, the pairs shared_edges
    finds; open ones (the bunny's holes) fall back; either way corner_groups numbers the
    corners exactly as the general graph does."""
    m = load_mesh_file(f"{MESHES}/{name}", "scene.yaml", 0)
    fn = face_normals(m.vertices[m.faces])
    corner_position = coincident_groups(m.vertices)[m.faces]
    twins = twin_slots(corner_position)
    assert (twins is not None) == closed
    if closed:
        assert np.array_equal(unordered_pairs(*twins),
                              unordered_pairs(*shared_edges(corner_position)))
    assert np.array_equal(corner_groups(corner_position, fn, angle),
                          general_groups(corner_position, fn, angle))


def test_twin_slots_refuse_open_fins_flipped_and_keep_a_pinched_vertex_split():
    """An open hinge, an edge of three faces and a face wound the other way have no
    twins; two tetrahedra touching at one vertex are closed and wound alike, so they
    pair, yet that vertex's two fans stay two groups even at 180 degrees."""
    vertices, faces = hinge(30.0)
    corner = coincident_groups(vertices)[faces]
    assert twin_slots(corner) is None
    assert twin_slots(np.vstack([corner, [[0, 1, 3], [1, 0, 3]]])) is None   # 3 faces on 0-1
    tet = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    assert twin_slots(tet) is not None
    flipped = tet.copy()
    flipped[3] = flipped[3, ::-1]
    assert twin_slots(flipped) is None
    points = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    vertices = np.vstack([points, -points[1:]])                  # vertex 0 shared
    faces = np.vstack([tet, np.where(tet == 0, 0, tet + 3)[:, ::-1]])
    corner = coincident_groups(vertices)[faces]
    assert twin_slots(corner) is not None
    fn = face_normals(vertices[faces])
    assert np.array_equal(corner_groups(corner, fn, 180.0), general_groups(corner, fn, 180.0))
    s = crease_normals(vertices, faces, fn, 180.0)
    assert len(s.normals) == len(vertices) + 1 and np.sum(s.vertex == 0) == 2


@pytest.mark.parametrize("n, spread", [(1, 1), (7, 3), (5000, 400), (5000, 2 ** 50)])
def test_unique_inverse_is_numpys(n, spread):
    """Packed keys (small ones) and numpy's own path (keys too wide to pack) alike."""
    key = np.random.default_rng(n).integers(0, spread, n)
    unique, inverse = unique_inverse(key)
    expected, expected_inverse = np.unique(key, return_inverse=True)
    assert np.array_equal(unique, expected)
    assert np.array_equal(inverse, expected_inverse.reshape(-1))


def test_a_fan_of_4096_faces_is_one_group():
    """A cylinder's cap centre: 4096 faces in a ring around one vertex, all coplanar."""
    m = make_primitive("cylinder", {"radius": 1.0, "height": 1.0, "sections": 4096})
    import trimesh.creation as tc

    t = tc.cylinder(radius=1.0, height=1.0, sections=4096)
    faces = np.asarray(t.faces, np.int64)
    fn = face_normals(np.asarray(t.vertices)[faces])
    s = crease_normals(np.asarray(t.vertices), faces, fn, 60.0)
    top = np.flatnonzero(fn[:, 2] > 0.5)
    assert len(top) == 4096 and np.allclose(s.normals[s.corners[top]], [0, 0, 1])
    assert np.allclose(m.vertex_normals[m.faces[top]], [0, 0, 1])


DIRECTIONAL = "[{type: directional, direction: [-0.4, -0.7, -0.6], color: [1, 1, 1]}]"


def render_matte(tmp_path, body: str, shade: str, eye=(2.2, 1.8, 3.0)):
    return render_text(tmp_path, f"""
        image: {{width: 96, height: 96}}
        camera: {{eye: {list(eye)}, look_at: [0, 0, 0], fov: 40}}
        lights: {DIRECTIONAL}
        objects:
          - {body}
            material: {{color: [0.8, 0.5, 0.3], ka: 0.1, kd: 0.8, ks: 0.0}}
            transform: {{rotate: [-90, 0, 0]}}
        """, shade=shade)


@pytest.mark.parametrize("shade", ["gouraud", "phong"])
def test_a_cube_under_a_directional_light_gives_each_face_one_colour(tmp_path, shade):
    flat = render_matte(tmp_path, "primitive: cube", "flat")
    smooth = render_matte(tmp_path, "primitive: cube", shade)
    covered = flat.face >= 0
    assert covered.mean() > 0.1
    assert np.array_equal(flat.face, smooth.face)
    assert np.abs(smooth.rgb - flat.rgb)[covered].max() < 1e-6
    assert len(np.unique(np.round(flat.rgb[covered], 5), axis=0)) == 3   # three faces seen


@pytest.mark.parametrize("shade", ["gouraud", "phong"])
def test_a_cylinders_cap_is_uniform(tmp_path, shade):
    body = "primitive: cylinder\n            radius: 0.6\n            height: 1.0"
    result = render_matte(tmp_path, body, shade, eye=(1.5, 2.5, 1.5))
    g_mesh = make_primitive("cylinder", {"radius": 0.6, "height": 1.0, "sections": 32})
    cap_faces = np.flatnonzero(np.abs(g_mesh.vertex_normals[g_mesh.faces[:, 0], 2]) > 0.5)
    cap = np.isin(result.face, cap_faces)
    assert cap.sum() > 200
    values = result.rgb[cap]
    assert np.ptp(values, axis=0).max() < 1e-6
    side = (result.face >= 0) & ~cap
    assert np.ptp(result.rgb[side][:, 0]) > 0.05      # the side is shaded round


def test_the_bunny_changes_on_fewer_than_half_a_percent_of_pixels():
    """The default crease angle against plain averaging (180 degrees), 8-bit pixels."""
    scene = load_scene(f"{MESHES}/../bunny.yaml")
    images = []
    for angle in (None, 180.0):
        s = scene if angle is None else dataclasses.replace(scene, objects=tuple(
            dataclasses.replace(o, crease_angle=angle) for o in scene.objects))
        rgb = render_scene(s, RenderOptions(width=640, height=480)).rgb
        images.append(np.round(np.clip(rgb, 0, 1) * 255))
    changed = np.any(images[0] != images[1], axis=-1).mean()
    assert 0 < changed < 0.005


@pytest.mark.parametrize("subdivisions", [0, 1, 3])
def test_a_subdivided_plane_covers_the_same_square_facing_up(subdivisions):
    m = plane(3.0, subdivisions)
    assert len(m.faces) == 2 * 4 ** subdivisions
    corners = m.vertices[m.faces]
    cross = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    assert np.all(cross[:, 1] > 0)                                    # every face faces +y
    assert math.isclose(0.5 * cross[:, 1].sum(), 9.0)                 # area = size^2
    assert np.all(np.abs(m.vertices[:, [0, 2]]) <= 1.5)


def test_a_subdivided_floor_shows_a_point_lights_falloff_under_gouraud(tmp_path):
    """Two triangles light only the four corners; a 32 x 32 grid puts a peak under the light."""
    def floor(subdivisions):
        return render_text(tmp_path, f"""
            image: {{width: 64, height: 64}}
            camera: {{eye: [0, 4, 0.01], look_at: [0, 0, 0], fov: 50}}
            lights: [{{type: point, position: [0, 0.3, 0], color: [1, 1, 1]}}]
            objects:
              - primitive: plane
                size: 4
                subdivisions: {subdivisions}
                material: {{color: [1, 1, 1], ka: 0.0, kd: 1.0, ks: 0.0}}
            """, shade="gouraud").rgb[..., 0]
    coarse, fine = floor(0), floor(5)
    assert np.ptp(coarse[20:44, 20:44]) < 0.05          # a plain blend of four dim corners
    assert fine[32, 32] > 0.8 and fine[32, 32] > 3 * fine[32, 4]


@pytest.mark.parametrize("where, angle, sharp", [
    ("object", 30, True), ("object", 60, False), ("scene", 30, True), (None, None, False)])
def test_the_crease_angle_key_of_an_object_or_the_scene(tmp_path, where, angle, sharp):
    """An icosahedron's faces meet at 41.8 degrees: sharp under 30, smooth under 60."""
    top = f"crease_angle: {angle}\n" if where == "scene" else ""
    key = f"\n            crease_angle: {angle}" if where == "object" else ""
    body = "primitive: icosphere\n            subdivisions: 0" + key
    def render(shade):
        return render_text(tmp_path, top + f"""
        image: {{width: 64, height: 64}}
        camera: {{eye: [0, 0, 3], look_at: [0, 0, 0], fov: 50}}
        lights: {DIRECTIONAL}
        objects:
          - {body}
            material: {{color: [0.8, 0.5, 0.3], ka: 0.1, kd: 0.8, ks: 0.0}}
        """.replace("\n        ", "\n"), shade=shade)

    flat, phong = render("flat"), render("phong")
    covered = flat.face >= 0
    difference = np.abs(phong.rgb - flat.rgb)[covered].max()
    assert (difference < 1e-6) == sharp
