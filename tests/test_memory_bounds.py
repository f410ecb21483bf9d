"""Memory bounded by the band, not by the depth complexity.

5000 copies of one quad (an 80 KB OBJ, 10000 triangles over the same pixels): the
scanline core rasterises a band's triangles in chunks of bounded fragment count, so the
render fits in a process limited to MEMORY_LIMIT of address space (all fragments at once
took 1.3 GB: 27 million fragments and their temporaries), and, the copies being
coplanar, it is the image of one quad, byte for byte.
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
