"""The package's imports run one way: no cycle, no import of a layer above, click in cli only.

Layers, top to bottom (a module may import its own layer and any layer below it):

    cli > tools > render > post > shading > hsr > pipeline > geometry > scene > io > color

with `cg4render` itself (the version), `errors`, `stages`, `memory` (the allocator's
policy) and `kernels` (the compiled loops), which import nothing of the package, as
leaves that anything may
import (the package's lazy public face, PUBLIC_FACE, is the one import from above).
Imports are read with ast, including those inside functions (lazy imports are still
dependencies); imports under `if TYPE_CHECKING:` are annotations only and skipped.
"""

import ast
import os
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "cg4render"
LAYERS = ("color", "io", "scene", "geometry", "pipeline", "hsr", "shading", "post", "render",
          "tools", "cli", "__main__")
LEAVES = ("cg4render", "cg4render.errors", "cg4render.stages", "cg4render.memory",
          "cg4render.kernels")
#: The package's own public face: `cg4render.render(...)`, `cg4render.Image` and
#: `cg4render.UserError` are imported by its __getattr__ on first use, so the package
#: may import these (and only these) from above; no module below imports the package.
PUBLIC_FACE = {"cg4render": {"cg4render.render", "cg4render.errors"}}


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def is_module(name: str) -> bool:
    rel = Path(*name.split("."))
    root = PACKAGE.parent
    return (root / rel).with_suffix(".py").is_file() or (root / rel / "__init__.py").is_file()


def type_checking_nodes(tree) -> set:
    """ids of the nodes under `if TYPE_CHECKING:`."""
    skipped = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and getattr(node.test, "id", None) == "TYPE_CHECKING":
            skipped |= {id(n) for body in node.body for n in ast.walk(body)}
    return skipped


def imports_of(path: Path) -> tuple[set, set]:
    """(cg4render modules imported, third-party top-level names imported) by one file."""
    tree = ast.parse(path.read_text())
    skipped = type_checking_nodes(tree)
    ours, theirs = set(), set()
    for node in ast.walk(tree):
        if id(node) in skipped:
            continue
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [f"{node.module}.{alias.name}" if is_module(f"{node.module}.{alias.name}")
                     else node.module for alias in node.names]
        else:
            continue
        for name in names:
            (ours if name.split(".")[0] == "cg4render" else theirs).add(
                name if name.startswith("cg4render") else name.split(".")[0])
    return ours, theirs


def graph() -> dict:
    return {module_name(p): imports_of(p) for p in sorted(PACKAGE.rglob("*.py"))}


def layer(module: str) -> int:
    if module in LEAVES:
        return -1
    return LAYERS.index(module.split(".")[1])


def test_every_module_is_in_a_layer():
    assert [m for m in graph() if m not in LEAVES and m.split(".")[1] not in LAYERS] == []


def test_no_import_of_a_layer_above():
    upward = [(m, dep) for m, (deps, _) in graph().items() for dep in deps
              if layer(dep) > layer(m) and dep not in PUBLIC_FACE.get(m, ())]
    assert upward == []


def test_no_import_cycle():
    edges = {m: {d for d in deps if d != m} for m, (deps, _) in graph().items()}
    state, cycles = {}, []

    def visit(node, trail):
        state[node] = "open"
        for nxt in sorted(edges.get(node, ())):
            if state.get(nxt) == "open":
                cycles.append(trail[trail.index(nxt):] + [nxt])
            elif nxt not in state:
                visit(nxt, trail + [nxt])
        state[node] = "done"

    for start in sorted(edges):
        if start not in state:
            visit(start, [start])
    assert cycles == []


def test_only_the_cli_imports_click():
    users = [m for m, (_, third) in graph().items() if "click" in third]
    assert users and all(m.startswith("cg4render.cli") for m in users), users


def test_the_checks_see_a_violation(tmp_path, monkeypatch):
    """The graph reader finds an upward, a lazy and a cyclic import when there is one."""
    fake = tmp_path / "cg4render"
    (fake / "color").mkdir(parents=True)
    (fake / "__init__.py").write_text("")
    (fake / "color" / "__init__.py").write_text("")
    (fake / "color" / "a.py").write_text("def f():\n    from cg4render.render import x\n")
    (fake / "render.py").write_text("from cg4render.color import a\n")
    monkeypatch.setattr(__import__(__name__), "PACKAGE", fake)
    found = graph()
    assert "cg4render.render" in found["cg4render.color.a"][0]
    assert [(m, d) for m, (deps, _) in found.items() for d in deps
            if layer(d) > layer(m)] == [("cg4render.color.a", "cg4render.render")]


def render_child(tmp_path, args: list, then: str, scene=None) -> str:
    """Python code that runs `cg4render SCENE -o tmp_path/out.png -q ARGS` in process
    (the command must succeed; SCENE: scenes/default.yaml unless given), then `then`."""
    scene = scene or PACKAGE.parent / "scenes" / "default.yaml"
    argv = ["cg4render", str(scene), "-o", str(tmp_path / "out.png"), "-q", *args]
    return ("import sys\n"
            "from cg4render.cli import main\n"
            f"sys.argv = {argv!r}\n"
            "try:\n    main()\nexcept SystemExit as e:\n    assert not e.code, e.code\n"
            + then)


def test_a_png_render_imports_only_what_it_runs(tmp_path):
    """`cg4render scene.yaml -o out.png` loads no halftone, compare, colour science or
    trimesh code (a plain OBJ) and no HSR algorithm but its own, though the render options name the halftone methods,
    and asks numpy's BLAS for one thread (cli.one_blas_thread) unless told otherwise."""
    import subprocess
    import sys

    code = render_child(tmp_path, [], (
        "heavy = [m for m in ('cg4render.post.halftone', 'cg4render.tools.compare', "
        "'cg4render.color.cie', 'trimesh', 'scipy', 'cg4render.hsr.painter', "
        "'cg4render.hsr.warnock', 'cg4render.hsr.abuffer') if m in sys.modules]\n"
        "assert not heavy, heavy\n"
        "import os\n"
        "print(os.environ.get('OPENBLAS_NUM_THREADS'))\n"))
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    out = subprocess.run([sys.executable, "-c", code], check=True, cwd=tmp_path, env=env,
                         capture_output=True, text=True).stdout
    assert (tmp_path / "out.png").stat().st_size > 0
    assert out.split() == ["1"]              # numpy's BLAS was asked for one thread
    # a number the user sets is kept
    out = subprocess.run([sys.executable, "-c", code], check=True, cwd=tmp_path,
                         env={**env, "OPENBLAS_NUM_THREADS": "2"}, capture_output=True,
                         text=True).stdout
    assert out.split() == ["2"]


def test_a_scene_of_every_primitive_renders_without_trimesh(tmp_path):
    """The primitives are built by cg4render.geometry.solids: trimesh (and the scipy it
    imports, 0.5-0.8 s together) is loaded only for the meshes numpy cannot read."""
    import subprocess
    import sys

    scene = tmp_path / "primitives.yaml"
    scene.write_text("image: {width: 64, height: 48}\nobjects:\n" + "".join(
        f"  - {{primitive: {p}, transform: {{translate: [{x}, 0, -4]}}}}\n"
        for p, x in [("plane", -2), ("cube", -1), ("cylinder", 0), ("icosphere", 1),
                     ("torus", 2)]))
    code = render_child(tmp_path, [], "print([m for m in ('trimesh', 'scipy') "
                        "if m in sys.modules])\n", scene=scene)
    out = subprocess.run([sys.executable, "-c", code], check=True, cwd=tmp_path,
                         capture_output=True, text=True).stdout
    assert (tmp_path / "out.png").stat().st_size > 0
    assert out.split() == ["[]"]


def test_a_one_thread_render_starts_no_thread_pool(tmp_path):
    """`--threads 1` runs every stage on the calling thread (render.worker_pool): no pool
    is made, and concurrent.futures (with the logging it imports) is never loaded."""
    import subprocess
    import sys

    code = render_child(tmp_path, ["--threads", "1"],
                        "print('concurrent.futures' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], check=True, cwd=tmp_path,
                         capture_output=True, text=True).stdout
    assert (tmp_path / "out.png").stat().st_size > 0
    assert out.split() == ["False"]


def test_a_render_imports_nothing_on_its_worker_threads(tmp_path):
    """Every module a render needs is imported on the main thread, before its workers
    start (kernels.preload): a worker importing while a signal interrupts the main
    thread's import could wait for the module's lock forever."""
    import subprocess
    import sys

    scene = PACKAGE.parent / "scenes" / "default.yaml"
    code = (
        "import sys, threading\n"
        "class Watch:\n"
        "    seen = []\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if threading.current_thread() is not threading.main_thread():\n"
        "            self.seen.append((threading.current_thread().name, name))\n"
        "        return None\n"
        "sys.meta_path.insert(0, Watch())\n"
        "from cg4render.render import RenderOptions, render_to_file\n"
        f"render_to_file({str(scene)!r}, {str(tmp_path / 'out.png')!r}, "
        "RenderOptions(threads=2))\n"
        "print(Watch.seen)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], check=True, cwd=tmp_path,
                         capture_output=True, text=True).stdout
    assert out.split("\n")[-2] == "[]", out
