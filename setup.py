"""The one compiled part of backhoe: the loop of method ``paper`` (backhoe/dynamics/_paper_kernel.c).

Everything else is in pyproject.toml.  Building needs a C compiler (gcc or
clang) and the Python headers.
"""

from setuptools import Extension, setup

setup(ext_modules=[Extension("backhoe.dynamics._paper_kernel", ["backhoe/dynamics/_paper_kernel.c"],
                             extra_compile_args=["-O3"])])
