"""The compiled part of the package: LM-cut's per-state computation. It is optional: where it
cannot be built (no C compiler), the package installs without it and uses the same algorithm in
Python (planner/heuristics/lmcut.py)."""

from setuptools import Extension, setup

setup(
    ext_modules=[
        Extension(
            "planner.heuristics._lmcut",
            ["planner/heuristics/_lmcut.c"],
            extra_compile_args=["-O2"],
            optional=True,
        )
    ]
)
