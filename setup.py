"""Build of the compiled kernels: every cg4render/kernels/*.pyx becomes an extension module.

The metadata lives in pyproject.toml; this file only lists the extensions. Each one is
optional: without a C compiler the package still installs (build_optional_ext), and
cg4render.kernels falls back to the numpy stages, which are the reference the kernels are
tested against.
"""

from glob import glob

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

try:
    from Cython.Build import cythonize
except ImportError:          # an sdist build without Cython: no kernels, numpy only
    cythonize = None

# IEEE arithmetic as numpy does it: no fused multiply-add, no reassociation, so a kernel
# can give the numpy stage's bytes
C_FLAGS = ["-O2", "-ffp-contract=off", "-fno-fast-math"]
DIRECTIVES = {"language_level": 3, "boundscheck": False, "wraparound": False,
              "initializedcheck": False, "cdivision": True}


def kernel_extensions():
    """One optional Extension per kernels/*.pyx, named cg4render.kernels.<stem>."""
    if cythonize is None:
        return []
    sources = sorted(glob("cg4render/kernels/*.pyx"))
    extensions = [Extension("cg4render.kernels." + path.rsplit("/", 1)[1][:-4], [path],
                            extra_compile_args=C_FLAGS, )
                  for path in sources]
    return cythonize(extensions, compiler_directives=DIRECTIVES, quiet=True)


class build_optional_ext(build_ext):
    """build_ext that leaves out a kernel it cannot compile, with one warning line.

    setuptools' own `optional` does not catch every way a compiler can fail (a missing
    `cc` ends in CalledProcessError), and an editable install then looks for the missing
    library; so each failure is caught here and the extension dropped from the outputs.
    """

    def build_extensions(self):
        self.check_extensions_list(self.extensions)
        built = []
        for ext in self.extensions:
            try:
                self.build_extension(ext)
                built.append(ext)
            except Exception as error:          # no compiler, no headers, a failed compile
                print(f"warning: kernel {ext.name} not built ({error}); "
                      "its numpy stage runs in its place")
        self.extensions = built


setup(ext_modules=kernel_extensions(), cmdclass={"build_ext": build_optional_ext})
