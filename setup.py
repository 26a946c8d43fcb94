"""Build hook for the one optional C extension; the rest of the metadata is in pyproject.toml.

``gcs_planner.link._fastreply`` answers an upload's mission requests in C (see its
source). It is optional: without a compiler the build goes on and the link uses its
pure-Python path, which gives the same bytes on the wire, only later.
"""

from setuptools import Extension, setup

setup(
    ext_modules=[
        Extension(
            "gcs_planner.link._fastreply",
            ["gcs_planner/link/_fastreply.c"],
            optional=True,
            extra_compile_args=["-O2", "-std=c99", "-Wall", "-Wextra", "-Wno-missing-field-initializers"],
        )
    ]
)
