"""Every real part in ../shared/parts plans end to end, or fails with its clear error.

The plan result validates against the packaged result schema, and every grip's ``p3``/``q3``
is its plane contact mapped through ``part_from_plane`` (the plane frame is the part's).
Independently of that frame, every contact lies on the part's surface as trimesh reads it
(within the slice's simplification tolerance) and in the plane through the com.
counterXP.3MF (2,164 slice features) takes minutes to plan and is left to the benchmark.
"""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path
from typing import Any

import jsonschema
import numpy as np
import pytest
import trimesh

from gripwatch.config import load_config
from gripwatch.errors import PartError
from gripwatch.pipeline import plan_part

SLOW = {"counterXP.3MF"}
ODD = {
    "empty.stl": "contains no triangles",
    "soup.stl": r"encloses no area \(72 open segments dropped\)$",
}


def _schema() -> dict[str, Any]:
    text = resources.files("gripwatch").joinpath("schemas/plan-result.json").read_text()
    return json.loads(text)


def _parts(folder: Path) -> list[str]:
    names = sorted(p.name for p in folder.iterdir() if p.is_file() and p.suffix != ".md")
    # odd/shared.STL (two cubes sharing an edge) is odd but plans: two touching squares
    return [n for n in names if n not in SLOW] + ["odd/shared.STL"]


@pytest.fixture(scope="module")
def validator() -> Any:
    schema = _schema()
    cls = jsonschema.validators.validator_for(schema)
    return cls(schema)


SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "parts"


@pytest.mark.parametrize("name", _parts(SHARED))
def test_shared_part_plans(shared_parts: Path, name: str, validator: Any) -> None:
    result = plan_part(shared_parts / name, load_config()).result
    errors = sorted(e.message for e in validator.iter_errors(result))
    assert not errors, errors[:3]
    m = np.asarray(result["slice"]["part_from_plane"])
    assert m.shape == (4, 4)
    for g in result["grips"]:
        for plane, part in (("p", "p3"), ("q", "q3")):
            expected = m @ np.array([*g[plane], 0.0, 1.0])
            atol = 1e-9 * max(1.0, float(np.abs(m).max()))
            assert np.allclose(g[part], expected[:3], rtol=0, atol=atol)
    assert result["counts"]["grips"] == len(result["grips"])
    assert result["grippable"] == bool(result["grips"])


@pytest.mark.parametrize(("name", "message"), sorted(ODD.items()))
def test_odd_parts_fail_clearly(shared_parts: Path, name: str, message: str) -> None:
    with pytest.raises(PartError, match=message):
        plan_part(shared_parts / "odd" / name, load_config())


# unit-less formats, so that the file's coordinates are the result's millimetres
UNITLESS = [n for n in _parts(SHARED) if Path(n).suffix.lower() in {".stl", ".ply"}
            and not n.startswith("odd/")]


@pytest.mark.parametrize("name", UNITLESS)
def test_contacts_lie_on_the_surface_in_the_plane_through_the_com(
        shared_parts: Path, name: str, tmp_path: Path) -> None:
    # a small stay-out and a wide stroke, so that the small and the big parts grip too
    settings = tmp_path / "gripwatch.toml"
    settings.write_text("[planner]\nepsilon = 0.01\nmax_opening = 1000.0\n")
    result = plan_part(shared_parts / name, load_config(settings)).result
    points = np.array([g[k] for g in result["grips"] for k in ("p3", "q3")]).reshape(-1, 3)
    assert len(points), f"{name}: no grips to check"
    mesh = trimesh.load(shared_parts / name, force="mesh")
    size = float(np.linalg.norm(mesh.extents))
    _, distance, _ = trimesh.proximity.closest_point(mesh, points)
    # simplification moves the outline by at most its tolerance; float32 files add ulps
    assert distance.max() <= result["params"]["simplify_tolerance"] + 1e-6 * size
    up = "xyz".index(result["part"]["up_axis"])
    assert np.allclose(points[:, up], result["part"]["com3"][up], rtol=0, atol=1e-9 * size)
