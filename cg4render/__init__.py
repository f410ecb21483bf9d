"""cg4render: a batch renderer of the classical pipeline (light, colour, shading, HSR).

    import cg4render
    image = cg4render.render("scene.yaml", shade="phong")   # -> cg4render.Image

`render`, `Image` and `UserError` load on first use, so importing the package (or one
of its leaf libraries, such as cg4render.color) costs nothing else.
"""

__version__ = "0.1.0"

_LAZY = {"render": "cg4render.render", "Image": "cg4render.api",
         "UserError": "cg4render.errors"}


def __getattr__(name):
    # PEP 562: `cg4render.render` is the callable module cg4render.render (see there)
    if name not in _LAZY:
        raise AttributeError(f"module 'cg4render' has no attribute {name!r}")
    import importlib

    module = importlib.import_module(_LAZY[name])
    return module if name == "render" else getattr(module, name)
