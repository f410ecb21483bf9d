"""Write the stress suite's large meshes into scenes/stress/generated/ (never committed).

`cg4render check` and `make stress` do this themselves when a scene needs a missing
one; the meshes are made by cg4render.tools.stress.GENERATED_MESHES, the same bytes every run.

    python scenes/stress/generate.py [OUT_DIR]
"""

import os
import sys

from cg4render.tools.stress import generate_meshes

if __name__ == "__main__":
    here = os.path.dirname(os.path.abspath(__file__))
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, "generated")
    for path in generate_meshes(out):
        print("wrote", path)
