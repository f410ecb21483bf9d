"""Write scenes/meshes/bracket.obj: a CAD-like part with no normals in the file.

An L-shaped profile with a filleted inner corner (a quarter circle in 8 steps of 11.25
degrees), extruded 1 unit along z: flat faces meeting at 90 degrees, one smooth curved
face. The two caps are single concave polygons (the OBJ reader triangulates them).

    python tools/make_bracket_obj.py
"""

import math
import os

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def profile():
    """(x, y) corners of the L, counter-clockwise, the fillet at the inner corner."""
    pts = [(0.0, 0.0), (2.0, 0.0), (2.0, 0.5)]
    r, cx, cy = 0.5, 1.0, 1.0                       # fillet centre, inner corner (0.5, 0.5)
    for i in range(9):                               # from (1.0, 0.5) to (0.5, 1.0)
        a = -math.pi / 2 - i * (math.pi / 2) / 8
        pts.append((cx + r * math.cos(a), cy + r * math.sin(a)))
    pts += [(0.5, 2.0), (0.0, 2.0)]
    return pts


def main():
    pts = profile()
    n = len(pts)
    lines = ["# A CAD-like bracket (tools/make_bracket_obj.py): no normals in the file"]
    lines += [f"v {x:.6f} {y:.6f} 0" for x, y in pts]
    lines += [f"v {x:.6f} {y:.6f} 1" for x, y in pts]
    lines.append("f " + " ".join(str(i + 1) for i in reversed(range(n))))       # z = 0
    lines.append("f " + " ".join(str(n + i + 1) for i in range(n)))             # z = 1
    for i in range(n):                                                          # sides
        j = (i + 1) % n
        lines.append(f"f {i + 1} {j + 1} {n + j + 1} {n + i + 1}")
    with open(os.path.join(ROOT, "scenes", "meshes", "bracket.obj"), "w") as fh:
        fh.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
