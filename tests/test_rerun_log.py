"""Plans logged through Recording + PlanLogger, read back from real .rrd files."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import trimesh
from rrd_readback import latest, load_result, read_recording, temporal

from gripwatch.drawing import ResultFormatError
from gripwatch.rerun_log import PlanLogger
from gripwatch.rerun_mesh import mesh_arrays
from gripwatch.sinks import Recording, RecordingClosedError, SinkOptions

T0 = 1_700_000_000_000_000_000  # ns


def box_mesh() -> tuple[np.ndarray, np.ndarray]:
    """The box the rectangle fixture is sliced from (y up, slice at y = 5)."""
    box = trimesh.creation.box(extents=(40.0, 10.0, 20.0))
    box.apply_translation((20.0, 5.0, -10.0))
    return np.asarray(box.vertices), np.asarray(box.faces)


def log(tmp_path: Path, plans: list[dict[str, Any]], *, top_n: int = 5) -> Path:
    """Log ``plans`` (kwargs of log_plan / log_error) to a fresh .rrd; return its path."""
    path = tmp_path / "session.rrd"
    with Recording(SinkOptions(rrd=str(path))) as recording:
        logger = PlanLogger(recording, top_n=top_n)
        for plan in plans:
            if "result" in plan:
                logger.log_plan(**plan)
            else:
                logger.log_error(**plan)
        assert recording.notes == []
    return path


def f32(values: Any) -> np.ndarray:
    return np.asarray(values, dtype=np.float32)


def test_entity_tree_and_values_equal_the_plan(tmp_path: Path) -> None:
    result = load_result("rectangle")
    path = log(tmp_path, [dict(result=result, revision=3, saved_at_ns=T0, mesh=box_mesh())])
    rows = read_recording(path)
    root = "/box_40x20"  # "box 40x20" sanitized
    for sub in (
        "world/mesh",
        "world/plane",
        "world/plane/slice/outer",
        "world/plane/grips/axes",
        "world/plane/cones/friction",
        "plane",
        "plane/slice/outer",
        "plane/slice/holes",
        "plane/com",
        "plane/grips/axes",
        "plane/grips/jaws",
        "plane/grips/labels",
        "plane/cones/friction",
        "plane/cones/access",
        "grips",
        "plan",
        "summary",
        "metrics/grips",
        "metrics/best_friction_use",
        "metrics/best_delta",
        "metrics/best_mu_required",
    ):
        assert f"{root}/{sub}" in rows, sub
    grips = result["grips"]
    # Every ranked grip, full precision, in the grips table.
    table = rows[f"{root}/grips"][-1]
    assert table["rank"] == [g["rank"] for g in grips]
    assert table["p"] == [g["p"] for g in grips]
    assert table["q"] == [g["q"] for g in grips]
    assert table["p3"] == [g["p3"] for g in grips]
    assert table["mu_required"] == [g["mu_required"] for g in grips]
    # The drawn axes run between the contacts (rerun stores float32).
    axes = rows[f"{root}/plane/grips/axes"][-1]["LineStrips2D:strips"]
    assert np.array_equal(f32(axes), f32([[g["p"], g["q"]] for g in grips]))
    # Timelines and counts.
    for entity in (f"{root}/grips", f"{root}/metrics/grips", f"{root}/plane/grips/axes"):
        assert [r["revision"] for r in temporal(rows[entity])] == [3]
        assert [r["saved_at"] for r in temporal(rows[entity])] == [T0]
    assert rows[f"{root}/metrics/grips"][-1]["Scalars:scalars"] == [float(len(grips))]
    assert rows[f"{root}/plan"][-1]["grips"] == [result["counts"]["grips"]]
    assert rows[f"{root}/plan"][-1]["pairs_total"] == [6]
    assert rows[f"{root}/metrics/best_delta"][-1]["Scalars:scalars"] == [0.0]


def test_slice_in_3d_uses_part_from_plane(tmp_path: Path) -> None:
    result = load_result("rectangle")
    path = log(tmp_path, [dict(result=result, revision=1, saved_at_ns=T0, mesh=box_mesh())])
    rows = read_recording(path)
    row = rows["/box_40x20/world/plane"][-1]
    # rerun stores mat3x3 column-major.
    mat = np.asarray(row["Transform3D:mat3x3"][0]).reshape(3, 3).T
    m = np.asarray(result["slice"]["part_from_plane"])
    assert np.array_equal(mat, m[:3, :3])
    assert np.array_equal(row["Transform3D:translation"][0], m[:3, 3])
    # The contacts drawn in the plane frame land on p3 / q3 once transformed (independent of
    # the planner's own p3: the fixture's p3 was written from the geometry).
    strips = np.asarray(rows["/box_40x20/world/plane/grips/axes"][-1]["LineStrips3D:strips"])
    for strip, grip in zip(strips, result["grips"], strict=True):
        assert np.allclose(strip[:, 2], 0.0)
        ends = strip @ mat.T + m[:3, 3]
        assert np.allclose(ends, [grip["p3"], grip["q3"]], atol=1e-5)
    # The mesh is the one given, in part coordinates.
    mesh = rows["/box_40x20/world/mesh"][-1]
    vertices, faces = box_mesh()
    assert np.array_equal(f32(mesh["Mesh3D:vertex_positions"]), f32(vertices))
    assert mesh["Mesh3D:triangle_indices"] == faces.tolist()
    # The up axis follows the part (y up): ViewCoordinates RIGHT_HAND_Y_UP = [R, U, B].
    assert rows["/box_40x20/world"][0]["ViewCoordinates:xyz"] == [[3, 1, 6]]


def test_holes_and_islands_are_separate_and_2d_parts_sit_at_z0(tmp_path: Path) -> None:
    result = load_result("plate_hole")
    path = log(tmp_path, [dict(result=result, revision=1, saved_at_ns=T0)])
    rows = read_recording(path)
    root = "/plate_with_hole"
    rings = {r["kind"]: r["points"] for r in result["slice"]["rings"]}
    outer = rows[f"{root}/plane/slice/outer"][-1]["LineStrips2D:strips"]
    holes = rows[f"{root}/plane/slice/holes"][-1]["LineStrips2D:strips"]
    assert np.array_equal(f32(outer), f32([rings["outer"] + rings["outer"][:1]]))
    assert np.array_equal(f32(holes), f32([rings["hole"] + rings["hole"][:1]]))
    plane = rows[f"{root}/world/plane"][-1]
    assert np.array_equal(np.asarray(plane["Transform3D:mat3x3"][0]).reshape(3, 3), np.eye(3))
    assert plane["Transform3D:translation"] == [[0.0, 0.0, 0.0]]
    holes3 = np.asarray(rows[f"{root}/world/plane/slice/holes"][-1]["LineStrips3D:strips"])
    assert np.array_equal(holes3[..., 2], np.zeros(holes3.shape[:-1]))
    assert f"{root}/world/mesh" not in rows  # no mesh for a 2D part
    assert rows[f"{root}/grips"][-1]["p3"] == [None, None]
    # The 2D view's y flip, so +y is up on screen.
    flip = np.asarray(rows[f"{root}/plane"][0]["Transform3D:mat3x3"][0]).reshape(3, 3)
    assert np.array_equal(flip, np.diag([1.0, -1.0, 1.0]))


def test_top_n_shown_all_in_the_data(tmp_path: Path) -> None:
    result = load_result("slotted_block")
    path = log(tmp_path, [dict(result=result, revision=1, saved_at_ns=T0)], top_n=1)
    rows = read_recording(path)
    axes = rows["/slotted_block/plane/grips/axes"][-1]["LineStrips2D:strips"]
    assert len(axes) == 1
    labels = rows["/slotted_block/plane/grips/labels"][-1]["Points2D:labels"]
    assert labels == ["#1 μ=0 δ=0 mm"]
    assert len(rows["/slotted_block/plane/cones/friction"][-1]["LineStrips2D:strips"]) == 2
    assert rows["/slotted_block/grips"][-1]["rank"] == [1, 2, 3, 4]


def test_cones_of_shown_grips(tmp_path: Path) -> None:
    result = load_result("slotted_block")
    path = log(tmp_path, [dict(result=result, revision=1, saved_at_ns=T0)], top_n=4)
    rows = read_recording(path)
    friction = rows["/slotted_block/plane/cones/friction"][-1]["LineStrips2D:strips"]
    features = {f["id"]: f for f in result["features"]}
    assert len(friction) == 2 * len(result["grips"])
    for k, grip in enumerate(result["grips"]):
        for side, (contact, fid) in enumerate(
            zip((grip["p"], grip["q"]), grip["features"], strict=True)
        ):
            cone = np.asarray(friction[2 * k + side], dtype=np.float64)
            assert np.allclose(cone[0], contact) and np.allclose(cone[-1], contact)
            rays = cone[1:-1] - np.asarray(contact)
            angles = np.degrees(np.arctan2(rays[:, 1], rays[:, 0]))
            off = (angles - features[fid]["normal_deg"] + 180.0) % 360.0 - 180.0
            half = features[fid]["half_angle_deg"]
            assert off.min() == pytest.approx(-half, abs=1e-4)
            assert off.max() == pytest.approx(half, abs=1e-4)
    # Grips 3 and 4 are perturbed and share a pair with two cones: drawn once.
    access = rows["/slotted_block/plane/cones/access"][-1]["LineStrips2D:strips"]
    cones = result["pairs"][2]["cones"]
    assert len(access) == len(cones)
    for outline, cone in zip(access, cones, strict=True):
        pts = np.asarray(outline, dtype=np.float64)
        rays = pts - np.asarray(cone["apex"])
        away = np.linalg.norm(rays, axis=1) > 1e-6
        angles = np.degrees(np.arctan2(rays[away, 1], rays[away, 0])) % 180.0
        assert angles.min() == pytest.approx(cone["theta_min_deg"] % 180.0, abs=1e-4)
        assert angles.max() == pytest.approx(cone["theta_max_deg"] % 180.0, abs=1e-4)


def test_revisions_scrub_and_an_error_keeps_the_last_good_geometry(tmp_path: Path) -> None:
    first = load_result("rectangle")
    second = copy.deepcopy(first)
    second["grips"] = second["grips"][:1]
    second["counts"]["grips"] = 1
    empty = copy.deepcopy(first)
    empty["grips"], empty["grippable"] = [], False
    name = first["part"]["name"]
    path = log(
        tmp_path,
        [
            dict(result=first, revision=1, saved_at_ns=T0, mesh=box_mesh()),
            dict(result=second, revision=2, saved_at_ns=T0 + 10, mesh=box_mesh(), previous=first),
            dict(
                part_name=name,
                path=first["part"]["path"],
                stage="load",
                message="file truncated",
                revision=3,
                saved_at_ns=T0 + 20,
            ),
            dict(result=empty, revision=4, saved_at_ns=T0 + 30, previous=second),
        ],
    )
    rows = read_recording(path)
    axes = rows["/box_40x20/plane/grips/axes"]
    assert [r["revision"] for r in axes] == [1, 2, 4]  # nothing logged at the error
    assert len(latest(axes, "LineStrips2D:strips", 2)) == 1
    assert len(latest(axes, "LineStrips2D:strips", 3)) == 1  # still revision 2's grip
    assert latest(axes, "LineStrips2D:strips", 4) == []  # no grip: none drawn
    errors = rows["/box_40x20/errors"]
    assert [(r["revision"], r["saved_at"]) for r in errors] == [(3, T0 + 20)]
    assert errors[0]["TextLog:level"] == ["ERROR"]
    assert "file truncated" in errors[0]["TextLog:text"][0]
    summary = {r["revision"]: r["TextDocument:text"][0] for r in rows["/box_40x20/summary"]}
    assert "revision 3 failed" in summary[3] and "still show revision 2" in summary[3]
    assert "lost 1 grip" in summary[2]
    assert "**Not grippable**" in summary[4]
    counts = temporal(rows["/box_40x20/metrics/grips"])
    assert [(r["revision"], r["Scalars:scalars"]) for r in counts] == [
        (1, [2.0]),
        (2, [1.0]),
        (4, [0.0]),
    ]
    # No best values for a revision without grips (no fake zero in the plot).
    assert [r["revision"] for r in temporal(rows["/box_40x20/metrics/best_delta"])] == [1, 2]
    # The mesh of revision 4 is unknown: cleared rather than left from revision 2.
    mesh = rows["/box_40x20/world/mesh"]
    assert [r["revision"] for r in mesh] == [1, 2, 4]
    assert "Clear:is_recursive" in mesh[-1] and "Mesh3D:vertex_positions" not in mesh[-1]


def test_logging_never_changes_a_result(tmp_path: Path) -> None:
    results = [load_result(n) for n in ("rectangle", "plate_hole", "slotted_block")]
    before = [json.dumps(r, sort_keys=True) for r in results]
    snapshot = copy.deepcopy(results)
    log(
        tmp_path,
        [
            dict(result=results[0], revision=1, saved_at_ns=T0, mesh=box_mesh()),
            dict(result=results[1], revision=1, saved_at_ns=T0),
            dict(result=results[2], revision=1, saved_at_ns=T0),
            dict(result=results[0], revision=2, saved_at_ns=T0 + 1, previous=results[0]),
        ],
    )
    assert results == snapshot
    assert [json.dumps(r, sort_keys=True) for r in results] == before


def test_parts_get_their_own_roots(tmp_path: Path) -> None:
    a = load_result("plate_hole")
    b = copy.deepcopy(a)
    b["part"]["name"] = "plate_with_hole"  # sanitizes like "plate with hole"
    path = log(
        tmp_path,
        [dict(result=a, revision=1, saved_at_ns=T0), dict(result=b, revision=1, saved_at_ns=T0)],
    )
    rows = read_recording(path)
    assert "/plate_with_hole/grips" in rows and "/plate_with_hole_2/grips" in rows


def test_bad_input_logs_nothing(tmp_path: Path) -> None:
    result = load_result("rectangle")
    bad = copy.deepcopy(result)
    bad["grips"][0]["features"] = ["r0e0", "nope"]
    path = tmp_path / "bad.rrd"
    with Recording(SinkOptions(rrd=str(path))) as recording:
        logger = PlanLogger(recording)
        with pytest.raises(ResultFormatError, match=r"grips\[0\]\.features"):
            logger.log_plan(bad, revision=1, saved_at_ns=T0)
        with pytest.raises(ResultFormatError, match="faces must be"):
            logger.log_plan(
                result, revision=1, saved_at_ns=T0, mesh=(box_mesh()[0], np.zeros((2, 3)))
            )
        with pytest.raises(ResultFormatError, match="face indices"):
            logger.log_plan(
                result, revision=1, saved_at_ns=T0, mesh=(box_mesh()[0], np.array([[0, 1, 8]]))
            )
        with pytest.raises(ResultFormatError, match="revision"):
            logger.log_plan(result, revision=-1, saved_at_ns=T0)
        # ring points that are not pairs of numbers, however they are wrong
        for points in ([[0, 0], [4, 0, 1], [4, 2], [0, 2]], [[0, 0], [4], [4, 2, 9], [0, 2]],
                       [[0, 0], ["x", 0], [4, 2], [0, 2]], ["ab", "cd", "ef"],
                       [[0, 0], [4, 0], [4, float("nan")]], [[0, 0], [4, 0]], 7):
            broken = copy.deepcopy(result)
            broken["slice"]["rings"][0]["points"] = points
            with pytest.raises(ResultFormatError, match=r"slice\.rings\[0\]: points must be"):
                logger.log_plan(broken, revision=1, saved_at_ns=T0)
    rows = read_recording(path)
    assert not any(e.startswith("/box_40x20") for e in rows)
    with pytest.raises(RecordingClosedError, match="already closed"):
        logger.log_plan(result, revision=1, saved_at_ns=T0)


def test_vertex_normals_point_outward_on_a_closed_mesh() -> None:
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=3.0)
    sphere.apply_translation((1.0, 2.0, 3.0))
    vertices, faces, normals = mesh_arrays((sphere.vertices, sphere.faces))
    assert vertices.dtype == np.float32 and faces.dtype == np.uint32
    radial = (sphere.vertices - [1.0, 2.0, 3.0]) / 3.0
    assert np.allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-6)
    # An icosphere's area-weighted vertex normal is within a few degrees of the radius.
    cos = np.sum(normals * radial, axis=1)
    assert cos.min() > math.cos(math.radians(5.0))
