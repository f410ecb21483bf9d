"""The renderer against an independent one: the multi-hit ray caster of tests/oracles.

Meshes not used by the other tests (Suzanne, an open mesh with a duplicate face, and a
torus) at 16 and 64 samples per pixel, flat-shaded (where MSAA and SSAA are one
computation) and Gouraud- and Phong-shaded with SSAA (every sample shaded, as the ray
caster shades every hit): the ray caster's box-filtered image (tests/oracles/raycast.py:
Moller-Trumbore per sample, no scanline core) gives the coverage of every pixel to 1/N
(a sample exactly on an edge is a tie the two settle differently) and the colour to
float32 rounding wherever both see the same surface; with glass (opacity < 1) every
algorithm's composite is the ray caster's over operator.
And a render at 8 times the size with one sample per pixel, averaged over 8 x 8 blocks,
is the 64-sample render: the two sample grids are the same points.
"""

import numpy as np
import pytest
from conftest import write_scene
from oracles.raycast import raycast

import cg4render.render
from cg4render import hsr
from cg4render.render import OPTION_CHOICES

# the built-in algorithms (tests elsewhere register toy ones in the same registry)
ALGORITHMS = [name for name in OPTION_CHOICES["hsr"] if name in hsr.available()]

W, H = 48, 36
HELD_OUT = """
image: {width: 48, height: 36, background: [0.1, 0.2, 0.3]}
camera: {eye: [-1.9, 1.5, 8.5], look_at: [-1.9, 1.3, 4.0], fov: 40}
lights:
  - {type: ambient, color: [1, 1, 1]}
  - {type: directional, direction: [-0.4, -1, -0.6], color: [0.8, 0.8, 0.8]}
  - {type: point, position: [-4, 3, 4], color: [0.5, 0.4, 0.3], attenuation: [1, 0.02, 0.005]}
objects:
  - mesh: {meshes}/suzanne.obj
    material: {color: [0.8, 0.5, 0.3], ka: 0.1, kd: 0.7, ks: 0.4, shininess: 40%s}
  - primitive: torus
    transform: {translate: [%s, 1.3, 4.0], scale: 0.5, rotate: [60, 0, 20]}
    material: {color: [0.3, 0.7, 0.4], ka: 0.1, kd: 0.7%s}
"""
OPAQUE = HELD_OUT % ("", "-0.6", "")
GLASS = HELD_OUT % (", opacity: 0.5", "-1.8", ", opacity: 0.3")
COLOURED = HELD_OUT % (", opacity: [0.8, 0.5, 0.2]", "-1.8", ", opacity: [0.2, 0.4, 0.9]")
FLOAT32 = 1e-6          # the renderer's images are float32; the ray caster's float64


@pytest.fixture(scope="module")
def held_out(tmp_path_factory):
    return write_scene(tmp_path_factory.mktemp("held_out"), OPAQUE)


@pytest.mark.parametrize("samples, shade, aa", [
    (16, "flat", "msaa"), (64, "flat", "msaa"), (16, "phong", "ssaa"), (64, "gouraud", "ssaa")])
def test_every_algorithm_matches_the_ray_caster_per_sample(held_out, samples, shade, aa):
    ray = raycast(held_out, W, H, samples, shade)
    covered = ray.alpha > 0
    edge = covered & (ray.alpha < 1)
    assert edge.sum() > 100 and covered.sum() > 400          # the comparison has content
    span = np.ptp(ray.rgb.reshape(-1, 3), axis=0).max()
    for name in ALGORITHMS:
        image = cg4render.render(held_out, hsr=name, shade=shade, samples=samples, aa=aa,
                                 threads=1)
        coverage = np.abs(image.alpha - ray.alpha)
        color = np.abs(image.rgb - ray.rgb).max(axis=2)
        # a tie moves one sample of a pixel, and few pixels hold one
        assert coverage.max() <= 1 / samples + FLOAT32, name
        assert color.max() <= span / samples + FLOAT32, name
        assert np.count_nonzero(coverage > FLOAT32) <= 0.01 * edge.sum(), name
        assert np.count_nonzero(color > FLOAT32) <= 0.01 * covered.sum(), name


@pytest.mark.parametrize("shade", ["flat", "phong"])
def test_glass_composites_as_the_ray_caster_does(tmp_path, shade):
    scene = write_scene(tmp_path, GLASS)
    ray = raycast(scene, W, H, 1, shade)
    assert ray.hits.max() >= 4                    # several layers seen through each other
    for name in ALGORITHMS:
        image = cg4render.render(scene, hsr=name, shade=shade, threads=1)
        assert np.abs(image.alpha - ray.alpha).max() <= FLOAT32, name
        assert np.abs(image.rgb - ray.rgb).max() <= FLOAT32, name


@pytest.mark.parametrize("samples, shade, aa", [(1, "flat", "msaa"), (1, "phong", "msaa"),
                                                (16, "flat", "msaa"), (16, "phong", "ssaa")])
def test_coloured_glass_composites_as_the_ray_caster_does(tmp_path, samples, shade, aa):
    """The held-out scene as coloured glass (a kt per channel, Suzanne's and the torus's
    differing): every algorithm's RGB, A and per-channel alphas (the EXR's AR AG AB)
    equal the ray caster's over operator run per channel, at every pixel, to float32
    rounding."""
    from cg4render.render import RenderOptions, render_scene
    from cg4render.scene import load_scene

    scene = write_scene(tmp_path, COLOURED)
    ray = raycast(scene, W, H, samples, shade)
    assert ray.hits.max() >= 4
    spread = np.ptp(ray.channel_alpha, axis=2)
    assert spread.max() > 0.5                     # the channels' alphas differ
    for name in ALGORITHMS:
        image = render_scene(load_scene(scene), RenderOptions(
            hsr=name, shade=shade, samples=samples, aa=aa, threads=1))
        assert np.abs(image.alpha - ray.alpha).max() <= FLOAT32, name
        assert np.abs(image.channel_alpha - ray.channel_alpha).max() <= FLOAT32, name
        assert np.abs(image.rgb - ray.rgb).max() <= FLOAT32, name


@pytest.mark.parametrize("shade, aa", [("flat", "msaa"), ("phong", "ssaa")])
def test_an_8x_render_box_filtered_is_the_64_sample_render(held_out, shade, aa):
    big = cg4render.render(held_out, shade=shade, width=8 * W, height=8 * H, threads=1)
    small = cg4render.render(held_out, shade=shade, aa=aa, samples=64, threads=1)
    boxed = big.rgb.astype(np.float64).reshape(H, 8, W, 8, 3).mean(axis=(1, 3))
    coverage = big.alpha.astype(np.float64).reshape(H, 8, W, 8).mean(axis=(1, 3))
    assert ((coverage > 0) & (coverage < 1)).sum() > 50
    assert np.abs(coverage - small.alpha).max() <= FLOAT32
    assert np.abs(boxed - small.rgb).max() <= FLOAT32
