"""Real planner results go through the archive unchanged and match the result schema."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path
from typing import Any

import jsonschema
import pytest
from archive_samples import HASH_A, T0_NS, session
from shapely.geometry import Polygon, box

from gripwatch.archive import ArchivedPlan, ArchiveWriter, read_archive, result_schema
from gripwatch.history import part_histories
from gripwatch.replay import iter_replay
from planner import PlanParams, plan

U = Polygon([(0, 0), (60, 0), (60, 40), (45, 40), (45, 12.5), (15, 12.5), (15, 40), (0, 40)])
PLATE = box(0, 0, 50, 30).difference(box(10, 10, 20, 20))


def _results() -> list[tuple[str, dict[str, Any]]]:
    return [
        ("rect", plan(box(0, 0, 40, 20), params=PlanParams(mu=0.3, epsilon=1.0)).to_json()),
        ("u", plan(U, params=PlanParams(mu=0.4, epsilon=0.5)).to_json()),
        ("plate", plan(PLATE, params=PlanParams(mu=0.5, epsilon=0.5, mode="both")).to_json()),
    ]


def _archived_alone(target: Path, result: dict[str, Any]) -> ArchivedPlan:
    """``result``, written as the one plan of a new archive at ``target``, read back."""
    with ArchiveWriter(target, session=session()) as w:
        w.write_plan(
            result,
            path="/p/r.geojson",
            name="r",
            content_hash=HASH_A,
            revision=1,
            saved_at_ns=T0_NS,
        )
    (archived,) = read_archive(w.paths).plans
    return archived


def test_planner_results_validate_and_round_trip(tmp_path: Path) -> None:
    validator = jsonschema.Draft202012Validator(result_schema())
    results = _results()
    with ArchiveWriter(tmp_path / "p.mcap", session=session()) as w:
        for k, (name, result) in enumerate(results, start=1):
            validator.validate(result)
            w.write_plan(
                result,
                path=f"/p/{name}.geojson",
                name=name,
                content_hash=HASH_A,
                revision=k,
                saved_at_ns=T0_NS + k,
            )
    archive = read_archive(w.paths)
    assert archive.notes == []
    assert [p.result for p in archive.plans] == [r for _n, r in results]
    assert [i.result for i in iter_replay(archive)] == [r for _n, r in results]
    assert [h.rows[0].grips for h in part_histories(iter_replay(archive))] == [
        len(r["grips"]) for _n, r in sorted(results)
    ]


def test_pipeline_result_of_a_geojson_part_validates_and_round_trips(tmp_path: Path) -> None:
    from gripwatch.config import load_config
    from gripwatch.pipeline import plan_part

    example = Path(__file__).resolve().parents[1] / "examples" / "bracket.geojson"
    result = plan_part(example, load_config()).result
    jsonschema.Draft202012Validator(result_schema()).validate(result)
    with ArchiveWriter(tmp_path / "g.mcap", session=session()) as w:
        w.write_plan(
            result,
            path=str(example),
            name=result["part"]["name"],
            content_hash=result["part"]["sha256"],
            revision=1,
            saved_at_ns=T0_NS,
        )
    (archived,) = read_archive(w.paths).plans
    assert archived.result == result
    assert archived.name == "bracket"


def test_infinite_values_are_archived_as_the_string_inf(tmp_path: Path) -> None:
    """JSON has no infinity; the archive writes "inf" as the config's JSON does."""
    result = plan(box(0, 0, 40, 20), params=PlanParams()).to_json()
    result["params"]["max_opening"] = math.inf  # as a result made before null was used
    with pytest.raises(ValueError, match="Out of range float"):  # why the writer steps in
        json.dumps(result, allow_nan=False)
    archived = _archived_alone(tmp_path / "inf.mcap", result)
    assert archived.result["params"]["max_opening"] == "inf"
    jsonschema.Draft202012Validator(result_schema()).validate(archived.result)
    archived.result["params"]["max_opening"] = math.inf
    assert archived.result == result


def test_unlimited_stroke_from_the_planner_is_null(tmp_path: Path) -> None:
    result = plan(box(0, 0, 40, 20), params=PlanParams(max_opening=math.inf)).to_json()
    jsonschema.Draft202012Validator(result_schema()).validate(result)
    archived = _archived_alone(tmp_path / "null.mcap", result)
    assert archived.result == result and archived.result["params"]["max_opening"] is None


@pytest.mark.parametrize(
    "drop",
    [("grips", 0, "p3"), ("grips", 0, "mode"), ("slice", "area"), ("warnings",), ("mass_kg",)],
)
def test_the_schema_requires_every_key_spec_says_a_result_has(drop: tuple[Any, ...]) -> None:
    # the schema let a result without p3, q3, theta_deg, mode, area, ... pass
    result = copy.deepcopy(_results()[0][1])
    jsonschema.Draft202012Validator(result_schema()).validate(result)
    *path, key = drop
    holder: Any = result
    for step in path:
        holder = holder[step]
    del holder[key]
    with pytest.raises(jsonschema.ValidationError, match=repr(key)):
        jsonschema.Draft202012Validator(result_schema()).validate(result)
