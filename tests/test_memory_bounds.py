"""Memory bounded by the band, not by the depth complexity.

5000 copies of one quad (an 80 KB OBJ, 10000 triangles over the same pixels): the
scanline core rasterises a band's triangles in chunks of bounded fragment count, so the
render fits in a process limited to MEMORY_LIMIT of address space (all fragments at once
took 1.3 GB: 27 million fragments and their temporaries), and, the copies being
coplanar, it is the image of one quad, byte for byte. Painter's (2.1 GB before its
depth windows) and Warnock (1.6 GB before it subdivided band by band) fit too, on the
copies and on 5000 parallel quads at distinct depths, with the z-buffer's bytes.
"""

import resource
import subprocess
import sys

import pytest

MEMORY_LIMIT = 800 << 20     # bytes of address space: the interpreter and libraries ~ 450 MB


def quads_scene(folder, copies: int, width: int, height: int) -> str:
    with open(folder / f"quads{copies}.obj", "w") as f:
        f.write("v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\n")
        f.write("f 1 2 3 4\n" * copies)
    path = folder / f"quads{copies}.yaml"
    path.write_text(f"image: {{width: {width}, height: {height}}}\n"
                    f"objects:\n  - mesh: quads{copies}.obj\n")
    return str(path)


def layers_scene(folder, layers: int, width: int, height: int) -> str:
    """`layers` parallel quads over the same pixels at distinct depths, nearest first."""
    with open(folder / f"layers{layers}.obj", "w") as f:
        for k in range(layers):
            z = -k / 2000
            f.write(f"v -1 -1 {z}\nv 1 -1 {z}\nv 1 1 {z}\nv -1 1 {z}\n")
        for k in range(layers):
            f.write("f {} {} {} {}\n".format(*range(4 * k + 1, 4 * k + 5)))
    path = folder / f"layers{layers}.yaml"
    path.write_text(f"image: {{width: {width}, height: {height}}}\n"
                    f"objects:\n  - mesh: layers{layers}.obj\n")
    return str(path)


def render_limited(scene: str, output: str, *args: str) -> subprocess.CompletedProcess:
    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))

    return subprocess.run([sys.executable, "-m", "cg4render", scene, "-o", output, *args],
                          preexec_fn=limit, capture_output=True, text=True, timeout=600)


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="RLIMIT_AS is Linux's")
def test_five_thousand_stacked_quads_render_in_bounded_memory(tmp_path):
    many = render_limited(quads_scene(tmp_path, 5000, 160, 120), str(tmp_path / "many.png"))
    assert many.returncode == 0, many.stderr
    one = render_limited(quads_scene(tmp_path, 1, 160, 120), str(tmp_path / "one.png"))
    assert one.returncode == 0, one.stderr
    assert (tmp_path / "many.png").read_bytes() == (tmp_path / "one.png").read_bytes()


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="RLIMIT_AS is Linux's")
@pytest.mark.parametrize("hsr", ["painter", "warnock"])
def test_depth_sorting_five_thousand_stacked_quads_fits_in_bounded_memory(tmp_path, hsr):
    """Copies (coplanar: the lowest index wins, as in the z-buffer) and distinct depths
    (the nearest wins), at 64x48: the copies send every Warnock area down to its pixel,
    10000 triangles each (before, both algorithms ran out of this limit here)."""
    for scene in (quads_scene(tmp_path, 5000, 64, 48), layers_scene(tmp_path, 5000, 64, 48)):
        images = []
        for algorithm in (hsr, "zbuffer"):
            out = tmp_path / f"{algorithm}.png"
            run = render_limited(scene, str(out), "--hsr", algorithm)
            assert run.returncode == 0, run.stderr
            images.append(out.read_bytes())
        assert images[0] == images[1]
