"""The distribution builds, and the installed package is complete, outside the repository.

These read pyproject.toml and the source tree rather than building: a build needs the
package registry, and the test environment's own setuptools may be older than the build's.
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]


def _pyproject() -> dict[str, Any]:
    with (REPO / "pyproject.toml").open("rb") as f:
        return tomllib.load(f)


def _lower_bound(requirements: list[str], name: str) -> tuple[int, ...]:
    for req in requirements:
        found = re.fullmatch(rf"\s*{re.escape(name)}\s*>=\s*([0-9.]+)\s*", req)
        if found:
            return tuple(int(x) for x in found.group(1).split("."))
    raise AssertionError(f"no {name}>=X among the build requirements {requirements}")


def test_the_build_backend_reads_the_license_field() -> None:
    # `license = "MIT"` is a PEP 639 expression: setuptools before 77 refuses the string
    # ("project.license must be valid exactly by one definition") and the build fails
    project, build = _pyproject()["project"], _pyproject()["build-system"]
    if isinstance(project.get("license"), str):
        assert _lower_bound(build["requires"], "setuptools") >= (77,)
