"""The generated benchmark meshes are what the benchmark says they are."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import trimesh
from parts_helpers import settings, slice_vertex_count

from gripwatch.bench.parts import _child, _rows, gear_plate
from gripwatch.parts import slice_part


@pytest.mark.parametrize("faces", [10_000, 100_000])
def test_gear_plate_is_a_closed_part_with_a_realistic_slice(tmp_path: Path, faces: int) -> None:
    mesh = gear_plate(faces)
    assert abs(len(mesh.faces) - faces) <= 0.05 * faces
    path = tmp_path / "gear.stl"
    path.write_bytes(mesh.export(file_type="stl"))
    part = slice_part(path, settings(density=1.0))
    assert part.com_source == "mass_properties" and part.warnings == ()
    polygons, holes, vertices = slice_vertex_count(part.polygons)
    assert (polygons, holes) == (1, 7)  # the gear, its bore and six lightening holes
    # about 2 sqrt(faces) outline corners; the plane also cuts every wall quad's diagonal
    assert 3.0 * math.sqrt(faces) <= vertices <= 5.0 * math.sqrt(faces)
    # a prism 20 mm tall: its volume is the slice's area times the height
    assert part.mass_kg == pytest.approx(sum(p.area for p in part.polygons) * 20.0, rel=1e-9)


def test_one_case_in_a_subprocess(shared_parts: Path) -> None:
    result, note = _child(shared_parts / "origin_inside.STL", 2, 120.0)
    assert note == "" and result is not None
    rows = _rows("origin_inside.STL", 0, result, note)
    by_metric = {row["metric"]: row for row in rows}
    assert set(by_metric) == {"median_ms", "slice_median_ms", "plan_ms", "peak_rss_mb"}
    assert all(row["faces"] == 28 and row["section"] == "parts" for row in rows)
    total = by_metric["median_ms"]["value"]
    assert total == pytest.approx(
        by_metric["slice_median_ms"]["value"] + by_metric["plan_ms"]["value"]
    )
    assert "slice has 4 vertices" in by_metric["median_ms"]["note"]  # a square, simplified
    assert 0 < by_metric["peak_rss_mb"]["value"] < 2000


def test_without_the_shared_part_files_the_bench_says_so(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # an installed gripwatch has no ../shared/parts beside it: the rows must not just
    # leave the real parts out
    from gripwatch.bench import parts as bench_parts

    missing = tmp_path / "shared" / "parts"
    monkeypatch.setattr(bench_parts, "_SHARED", missing)
    monkeypatch.setattr(bench_parts, "gear_plate", lambda faces: trimesh.creation.box())
    monkeypatch.setattr(bench_parts, "_child", lambda path, repeats, budget: (None, "skipped"))
    rows = bench_parts.run(quick=True)
    notes = [row for row in rows if row["case"] == "shared part files"]
    assert len(notes) == 1 and str(missing) in notes[0]["note"]
    assert notes[0]["value"] == 0 and notes[0]["target"] is None
    assert {row["case"] for row in rows} - {"shared part files"} == {
        "gear-10k.stl (generated)",
        "gear-100k.stl (generated)",
    }
