"""The distribution builds, and the installed package is complete, outside the repository.

These read pyproject.toml and the source tree rather than building: a build needs the
package registry, and the test environment's own setuptools may be older than the build's.
"""

from __future__ import annotations

import ast
import re
import sys
import tomllib
from importlib import metadata
from pathlib import Path
from typing import Any

import pytest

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


def _normalized(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def _requirement_name(requirement: str) -> str:
    found = re.match(r"[A-Za-z0-9._-]+", requirement)
    assert found, requirement
    return _normalized(found.group(0))


def _imported_top_level(folder: Path) -> dict[str, str]:
    """Every top-level module a file below ``folder`` imports, with one file that does."""
    found: dict[str, str] = {}
    for path in sorted(folder.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            else:
                continue
            for name in names:
                found.setdefault(name.split(".")[0], str(path.relative_to(REPO)))
    return found


def test_every_module_the_package_imports_is_a_declared_dependency() -> None:
    # a module that only arrives as another package's dependency can go away with that
    # package's next release; the installed gripwatch must ask for what it imports itself
    project = _pyproject()["project"]
    declared = {_requirement_name(req) for req in project["dependencies"]}
    ours = {"gripwatch", "planner"}
    distributions = metadata.packages_distributions()
    undeclared = {}
    for folder in ("gripwatch", "planner"):
        for module, where in _imported_top_level(REPO / folder).items():
            if module in sys.stdlib_module_names or module in ours:
                continue
            dists = {_normalized(d) for d in distributions.get(module, [module])}
            if not dists & declared:
                undeclared[module] = (sorted(dists), where)
    assert undeclared == {}


def test_the_sdist_holds_the_docs_the_config_the_examples_and_every_test_file(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # MANIFEST.in applied the way setuptools builds the sdist's file list (a Python 3.12
    # venv has no setuptools unless asked for)
    FileList = pytest.importorskip("setuptools.command.egg_info").FileList

    monkeypatch.chdir(REPO)
    files = FileList()
    # the folders in question, not the whole tree (a .venv in the checkout is large)
    files.allfiles = [
        path.relative_to(REPO).as_posix()
        for folder in ("docs", "configs", "examples", "tests", "recordings")
        for path in sorted((REPO / folder).rglob("*"))
        if path.is_file()
    ]
    for line in (REPO / "MANIFEST.in").read_text(encoding="utf-8").splitlines():
        if line.strip() and not line.lstrip().startswith("#"):
            files.process_template_line(line)
    shipped = set(files.files)
    wanted = {
        path.relative_to(REPO).as_posix()
        for folder in ("docs", "configs", "examples", "tests")
        for path in (REPO / folder).rglob("*")
        if path.is_file() and "__pycache__" not in path.parts
    }
    assert {"tests/conftest.py", "configs/default.toml", "examples/bracket.geojson"} <= wanted
    assert sorted(wanted - shipped) == []
    assert [f for f in shipped if f.endswith(".pyc") or f.startswith("recordings/")] == []


def test_the_parts_page_example_runs_from_any_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # an installed gripwatch has no repository around it: the example must not name a
    # file relative to the repository's root
    text = (REPO / "docs" / "parts.md").read_text(encoding="utf-8")
    block = re.search(r"```python\n(.*?)```", text, re.S)
    assert block, "docs/parts.md shows no Python example"
    monkeypatch.chdir(tmp_path)
    namespace: dict[str, Any] = {}
    exec(compile(block.group(1), "docs/parts.md", "exec"), namespace)
    part = namespace["part"]
    assert "(20.69..., 15.69..., 5.0), \"mass_properties\"" in block.group(1)
    assert [f"{v:.2f}" for v in part.com3] == ["20.69", "15.69", "5.00"]
    assert part.com_source == "mass_properties"


def test_the_version_gripwatch_reports_is_the_distributions() -> None:
    # `gripwatch --version`, the archive's session record and the MCAP header's library
    # say gripwatch.__version__; the wheel's metadata says pyproject's
    import gripwatch

    assert gripwatch.__version__ == _pyproject()["project"]["version"]


def test_every_data_file_of_the_packages_is_in_the_wheel() -> None:
    # the wheel holds the .py files of each package and, of the rest, what package-data
    # names: a schema, demo part or config added beside them must be named there too
    package_data = _pyproject()["tool"]["setuptools"]["package-data"]
    missing = []
    for package in ("gripwatch", "planner"):
        root = REPO / package
        named = {p for pattern in package_data.get(package, []) for p in root.glob(pattern)}
        for path in sorted(root.rglob("*")):
            if not path.is_file() or path.suffix in (".py", ".pyc") or "__pycache__" in path.parts:
                continue
            if path not in named:
                missing.append(path.relative_to(REPO).as_posix())
    assert missing == []


def test_the_license_file_is_the_license_the_metadata_names() -> None:
    project = _pyproject()["project"]
    files = project.get("license-files", [])
    assert files, "the metadata names a license but ships no license text"
    for name in files:
        text = (REPO / name).read_text(encoding="utf-8")
        assert text.splitlines()[0] == f"{project['license']} License"
