"""cg4render: a batch renderer of the classical pipeline (light, colour, shading, HSR).

    import cg4render
    image = cg4render.render("scene.yaml", shade="phong")   # -> cg4render.Image

`render`, `Image` and `UserError` load on first use, so importing the package (or one
of its leaf libraries, such as cg4render.color) costs nothing else.
"""

__version__ = "0.1.0"


def __getattr__(name):
    """The public face, imported on first use (PEP 562)."""
    if name in ("render", "Image"):
        # import_module, not `from cg4render import render`: that asks this package for
        # the attribute first, which lands here again before the submodule is loaded
        import importlib

        render = importlib.import_module("cg4render.render")   # a callable module
        return render if name == "render" else render.Image
    if name == "UserError":
        from cg4render.errors import UserError

        return UserError
    raise AttributeError(f"module 'cg4render' has no attribute {name!r}")
