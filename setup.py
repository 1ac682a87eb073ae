"""The one compiled part of backhoe: the loop of method ``paper`` (backhoe/dynamics/_paper_kernel.c).

Everything else is in pyproject.toml.  The extension is optional: building
it needs a C compiler (gcc or clang) and the Python headers; where they are
missing the build is skipped with a warning, the install succeeds and
``paper`` runs on its numpy path (``backhoe --version`` says which).
"""

from setuptools import Extension, setup

setup(ext_modules=[Extension("backhoe.dynamics._paper_kernel", ["backhoe/dynamics/_paper_kernel.c"],
                             extra_compile_args=["-O3"], optional=True)])
