"""``gripwatch plan`` on GeoJSON slices: JSON, flags, several parts, one-line errors."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

import gripwatch
import planner
from gripwatch.cli import main

REPO = Path(__file__).resolve().parents[1]
EXAMPLE = REPO / "examples" / "bracket.geojson"


def _write(path: Path, geometry: dict, **props: object) -> Path:
    path.write_text(json.dumps({"type": "Feature", "properties": props, "geometry": geometry}))
    return path


def rect(tmp_path: Path, name: str = "rect.geojson", **props: object) -> Path:
    ring = [[0, 0], [40, 0], [40, 20], [0, 20], [0, 0]]
    return _write(tmp_path / name, {"type": "Polygon", "coordinates": [ring]}, **props)


def test_plan_json_rectangle_hand_computed(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # A 40 x 20 rectangle, com at its centre: the two grips across the opposite sides
    # through the com, phi = 0 and delta = 0, widths 20 and 40 (docs/grip-model.md).
    assert main(["plan", str(rect(tmp_path)), "--json", "--mu", "0.3", "--epsilon", "1"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["counts"] == {"pairs_total": 6, "pairs_friction_ok": 2, "grips": 2}
    widths = sorted(g["width"] for g in doc["grips"])
    assert widths == pytest.approx([20.0, 40.0], abs=1e-12)
    for g in doc["grips"]:
        assert g["phi_deg"] == pytest.approx(0.0, abs=1e-12)
        assert g["delta"] == pytest.approx(0.0, abs=1e-9)
        assert g["objective"] == "both" and not g["perturbed"]
        mid = [(g["p"][i] + g["q"][i]) / 2 for i in range(2)]
        assert mid == pytest.approx([20.0, 10.0], abs=1e-9)
    assert doc["params"]["mu"] == 0.3 and doc["params"]["epsilon"] == 1.0
    assert doc["part"]["format"] == "geojson" and doc["part"]["com_source"] == "area_centroid"


def test_plan_file_api_equals_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = rect(tmp_path, com=[10, 5])
    api = gripwatch.plan_file(str(path), mu=0.4, epsilon=0.5, rank_by="torque")
    assert (
        main(
            ["plan", str(path), "--json", "--mu", "0.4", "--epsilon", "0.5", "--rank-by", "torque"]
        )
        == 0
    )
    assert json.loads(capsys.readouterr().out) == api
    assert api["slice"]["com"] == [10.0, 5.0]
    assert api["part"]["com_source"] == "given"


def test_declared_units_are_converted_to_part_units(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # A 40 x 20 cm rectangle, com given at (10, 5) cm, planned in mm: 400 x 200 with the
    # com at (100, 50), and the two grips across it through the com, 200 and 400 wide.
    path = rect(tmp_path, units="cm", com=[10, 5])
    assert main(["plan", str(path), "--json", "--max-opening", "1000"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["units"] == "mm"
    assert doc["slice"]["rings"][0]["points"] == [[0, 0], [400, 0], [400, 200], [0, 200]]
    assert doc["slice"]["com"] == [100.0, 50.0] and doc["part"]["com_source"] == "given"
    assert sorted(g["width"] for g in doc["grips"]) == pytest.approx([200.0, 400.0], abs=1e-9)
    assert doc["warnings"] == ["the file declares cm; converted to mm (x10)"]
    assert gripwatch.plan_file(path, max_opening=1000.0) == doc  # the Python API: the same
    # the planner takes the units as the label of the numbers it gets, and converts nothing
    polygons, com, units = planner.slice_from_geojson(json.loads(path.read_text()))
    assert (polygons.bounds, com, units) == ((0.0, 0.0, 40.0, 20.0), (10.0, 5.0), "cm")


def test_the_bracket_in_inches_plans_in_millimetres(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # its area centroid: base 720 at (30, 6), tower 216 at (32, 21), hole -48 at (12, 6);
    # area 888, so (27936 / 888, 8568 / 888) in, times 25.4 in mm
    doc = json.loads(EXAMPLE.read_text())
    doc["properties"]["units"] = "in"
    path = tmp_path / "bracket_in.geojson"
    path.write_text(json.dumps(doc))
    assert main(["plan", str(path), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["units"] == "mm" and result["part"]["com_source"] == "area_centroid"
    want = [27936 / 888 * 25.4, 8568 / 888 * 25.4]
    assert result["slice"]["com"] == pytest.approx(want, rel=1e-12)
    assert result["slice"]["area"] == pytest.approx(888 * 25.4**2, rel=1e-12)
    assert result["warnings"] == ["the file declares in; converted to mm (x25.4)"]
    assert main(["plan", str(path)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].endswith(" mm")
    assert out[1] == "  warning: the file declares in; converted to mm (x25.4)"


def test_a_conversion_keeps_every_digit_and_round_factors_stay_round() -> None:
    from gripwatch.parts.units import unit_scale

    # cm to in is 1 / 2.54, which 12 digits (0.393700787402) cut 1e-12 short
    assert unit_scale("x.geojson", "cm", "in") == pytest.approx(1 / 2.54, rel=1e-15, abs=0)
    assert unit_scale("x.geojson", "mm", "in") == pytest.approx(1 / 25.4, rel=1e-15, abs=0)
    # and the round ones are exactly round, as their notes print them
    assert [unit_scale("x", a, b) for a, b in [("m", "mm"), ("in", "mm"), ("cm", "mm"),
                                                ("mm", "m"), ("micron", "mm")]] == [
        1000.0, 25.4, 10.0, 0.001, 0.001]


def test_units_spelled_otherwise_but_equal_give_no_warning(tmp_path: Path) -> None:
    result = gripwatch.plan_file(rect(tmp_path, units="Millimeters"))
    assert result["units"] == "mm" and result["warnings"] == []
    assert result["slice"]["rings"][0]["points"] == [[0, 0], [40, 0], [40, 20], [0, 20]]


def test_unknown_units_are_refused_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = rect(tmp_path, "x.geojson", units="furlong")
    problem = "declares units 'furlong' (properties.units) that cannot be converted to 'mm'"
    assert main(["plan", str(path)]) == 2
    assert capsys.readouterr().err == f"gripwatch: {path}: {problem}\n"
    assert main(["plan", str(path), "--json"]) == 2
    error = json.loads(capsys.readouterr().out)["error"]
    assert error == {"path": str(path), "stage": "load", "message": problem}


def test_com_override_names_a_geojson_slice(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # The override is in part.units (mm), like the converted slice (a 400 x 200 mm
    # rectangle), and wins over properties.com; its z has no use in a 2D slice. Through
    # the com (100, 50): the grip across the height at x = 100, the one along at y = 50.
    path = rect(tmp_path, "r.geojson", units="cm", com=[1, 1])
    cfg = tmp_path / "c.toml"
    cfg.write_text(
        '[planner]\nmax_opening = 1000.0\n[part.com_override]\n"r.geojson" = [100, 50, 7]\n'
    )
    assert main(["plan", str(path), "--json", "--config", str(cfg)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["slice"]["com"] == [100.0, 50.0] and doc["part"]["com_source"] == "override"
    assert doc["warnings"] == [
        "the file declares cm; converted to mm (x10)",
        "part.com_override's third number (7) is not used: a GeoJSON slice is 2D, "
        "its com is (100, 50)",
    ]
    ends = sorted([*g["p"], *g["q"]] for g in doc["grips"])
    assert ends[0] == pytest.approx([100, 0, 100, 200], abs=1e-9)
    assert ends[1] == pytest.approx([400, 50, 0, 50], abs=1e-9)
    assert [g["delta"] for g in doc["grips"]] == pytest.approx([0.0, 0.0], abs=1e-9)
    cfg.write_text('[part.com_override]\n"r.geojson" = [100, 50, 0]\n')  # z = 0: no word
    assert gripwatch.plan_file(path, config=cfg, max_opening=1000.0)["warnings"] == [
        "the file declares cm; converted to mm (x10)"
    ]


def test_a_density_gives_a_geojson_slice_no_mass_and_says_so(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cfg = tmp_path / "c.toml"
    cfg.write_text("[part]\ndensity = 7.85e-6\n")
    assert main(["plan", str(rect(tmp_path)), "--json", "--config", str(cfg)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["mass_kg"] is None and [g["torque"] for g in doc["grips"]] == [None, None]
    assert doc["warnings"] == ["no mass: a GeoJSON slice has no volume, so part.density is unused"]
    assert main(["plan", str(rect(tmp_path)), "--config", str(cfg)]) == 0
    shown = capsys.readouterr().out.splitlines()[1]
    assert shown == "  warning: no mass: a GeoJSON slice has no volume, so part.density is unused"


def test_the_geojson_example_of_docs_parts_md_plans_as_described(tmp_path: Path) -> None:
    section = (REPO / "docs" / "parts.md").read_text(encoding="utf-8").split(
        "## GeoJSON slices", 1
    )[1]
    block = re.search(r"```json\n(.*?)```", section, re.S)
    assert block
    feature = json.loads(block.group(1))
    path = tmp_path / "plate.geojson"
    path.write_text(block.group(1))
    result = gripwatch.plan_file(path)
    assert result["slice"]["area"] == 700.0  # 40 x 20 - 10 x 10
    assert result["slice"]["com"] == [20.0, 10.0] and result["part"]["com_source"] == "given"
    assert [r["kind"] for r in result["slice"]["rings"]] == ["outer", "hole"]
    assert result["part"]["up_axis"] is None and result["slice"]["part_from_plane"] is None
    # the same Feature in a FeatureCollection, or with an unclosed outline wound the
    # other way, plans the same grips
    collection = {"type": "FeatureCollection", "features": [feature]}
    (tmp_path / "c.geojson").write_text(json.dumps(collection))
    assert gripwatch.plan_file(tmp_path / "c.geojson")["grips"] == result["grips"]
    feature["geometry"]["coordinates"][0] = [[0, 0], [0, 20], [40, 20], [40, 0]]
    (tmp_path / "u.geojson").write_text(json.dumps(feature))
    unclosed = gripwatch.plan_file(tmp_path / "u.geojson")
    assert unclosed["slice"]["area"] == 700.0
    ends = sorted([*g["p"], *g["q"]] for g in unclosed["grips"])
    assert ends == sorted([*g["p"], *g["q"]] for g in result["grips"])
    # a bare Polygon has no properties: the area centroid, (15000 / 700, 10)
    (tmp_path / "b.geojson").write_text(json.dumps(feature["geometry"]))
    bare = gripwatch.plan_file(tmp_path / "b.geojson")
    assert bare["part"]["com_source"] == "area_centroid"
    assert bare["slice"]["com"] == pytest.approx([15000 / 700, 10.0], rel=1e-12)


def test_plan_table_and_several_parts(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    a = rect(tmp_path, "a.geojson")
    assert main(["plan", str(a), str(EXAMPLE)]) == 0
    out = capsys.readouterr().out
    assert "a.geojson: 2 grips" in out
    assert "bracket.geojson:" in out
    assert main(["plan", str(a), str(EXAMPLE), "--json"]) == 0
    docs = json.loads(capsys.readouterr().out)
    assert [d["part"]["name"] for d in docs] == ["a", "bracket"]


def test_config_file_and_flag_precedence(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cfg = tmp_path / "c.toml"
    cfg.write_text("[planner]\nmu = 0.1\nepsilon = 2.0\n")
    assert main(["plan", str(rect(tmp_path)), "--json", "--config", str(cfg), "--mu", "0.2"]) == 0
    params = json.loads(capsys.readouterr().out)["params"]
    assert params["mu"] == 0.2 and params["epsilon"] == 2.0


@pytest.mark.parametrize(
    ("content", "match"),
    [
        ("{not json", "not valid JSON"),
        (
            json.dumps(
                {
                    "type": "Feature",
                    "properties": {},
                    "geometry": {
                        "type": "Polygon",
                        "coordinates": [[[0, 0], [1, 1], [1, 0], [0, 1], [0, 0]]],
                    },
                }
            ),
            "invalid polygon: Self-intersection",
        ),
        (
            json.dumps(
                {
                    "type": "Feature",
                    "properties": {},
                    "geometry": {
                        "type": "Polygon",
                        "coordinates": [[[0, 0], [1, 0], [2, 0], [0, 0]]],
                    },
                }
            ),
            "zero-area",
        ),
        (
            json.dumps(
                {
                    "type": "Feature",
                    "properties": {},
                    "geometry": {"type": "Polygon", "coordinates": [[[0, 0], [1, 0], [0, 0]]]},
                }
            ),
            "at least 3 distinct vertices",
        ),
        (
            '{"type": "Feature", "properties": {}, "geometry": {"type": "Polygon", '
            '"coordinates": [[[0, 0], [1, 0], [NaN, 1], [0, 0]]]}}',
            "not finite",
        ),
        (
            json.dumps(
                {
                    "type": "Feature",
                    "properties": {"com": ["x", 1]},
                    "geometry": {
                        "type": "Polygon",
                        "coordinates": [[[0, 0], [1, 0], [1, 1], [0, 0]]],
                    },
                }
            ),
            "com must be two finite numbers",
        ),
        (
            json.dumps({"type": "Feature", "geometry": {"type": "Point", "coordinates": [0, 0]}}),
            "Polygon or MultiPolygon",
        ),
    ],
)
def test_bad_input_one_line_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], content: str, match: str
) -> None:
    path = tmp_path / "bad.geojson"
    path.write_text(content)
    assert main(["plan", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(path) in err and match in err
    assert "Traceback" not in err
    assert main(["plan", str(path), "--json"]) == 2
    doc = json.loads(capsys.readouterr().out)
    assert doc["error"]["path"] == str(path) and match in doc["error"]["message"]
    assert doc["error"]["stage"] == ("read" if match == "not valid JSON" else "plan")


@pytest.mark.parametrize(
    ("flags", "match"),
    [
        (["--mu", "-0.1"], "command line: --mu: -0.1: must be >= 0"),
        (["--epsilon", "-1"], "command line: --epsilon: -1: must be >= 0"),
        (["--epsilon=-1e0"], "command line: --epsilon: -1e0: must be >= 0"),
        (["--min-opening", "10", "--max-opening", "5"],
         "command line: --min-opening: 10: must not exceed max_opening = 5 (from --max-opening)"),
        (["--corner-angle", "-5"], "command line: --corner-angle: -5: must be >= 0"),
        (["--mu", "nan"], "--mu"),
    ],
)
def test_bad_parameters_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], flags: list[str], match: str
) -> None:
    assert main(["plan", str(rect(tmp_path)), *flags]) == 2
    err = capsys.readouterr().err
    assert err.startswith("gripwatch: ") and match in err and err.count("\n") == 1
    # the check command takes the same flags and names them the same way
    assert main(["check", str(rect(tmp_path)), *flags]) == 2
    assert capsys.readouterr().err == err
    if flags[0] == "--mu":
        assert main(["check", str(rect(tmp_path)), "--max-mu-required", "-1"]) == 2
        err = capsys.readouterr().err
        assert err == "gripwatch: command line: --max-mu-required: -1: must be >= 0\n"


@pytest.mark.parametrize(
    ("planner", "flags", "expected"),
    [
        # the config's value was blamed on the flag never given: "--min-opening: None"
        ("min_opening = 20", ["--max-opening", "10"],
         "{toml}: planner.min_opening: 20: must not exceed max_opening = 10 (from --max-opening)"),
        ("max_opening = 10", ["--min-opening", "20"],
         "command line: --min-opening: 20: must not exceed max_opening = 10 (from {toml})"),
        ("", ["--min-opening", "200"],
         "command line: --min-opening: 200: must not exceed max_opening = 150 "
         "(from <packaged default.toml>)"),
        ("min_opening = 20\nmax_opening = 10", [],
         "{toml}: planner.min_opening: 20: must not exceed max_opening = 10 (from {toml})"),
    ],
)
def test_an_opening_clash_names_where_each_value_came_from(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    planner: str,
    flags: list[str],
    expected: str,
) -> None:
    toml = tmp_path / "c.toml"
    toml.write_text(f"[planner]\n{planner}\n")
    line = f"gripwatch: {expected.format(toml=toml)}\n"
    for command in ("plan", "check"):
        assert main([command, str(rect(tmp_path)), "--config", str(toml), *flags]) == 2
        captured = capsys.readouterr()
        assert (captured.out, captured.err) == ("", line)


@pytest.mark.parametrize(
    ("planner", "kwargs", "expected"),
    [
        ("min_opening = 20", {"max_opening": 10},
         "{toml}: planner.min_opening: 20: must not exceed max_opening = 10 (from arguments)"),
        ("max_opening = 10", {"min_opening": 20},
         "arguments: min_opening: 20: must not exceed max_opening = 10 (from {toml})"),
    ],
)
def test_plan_file_names_where_each_clashing_opening_came_from(
    tmp_path: Path, planner: str, kwargs: dict[str, float], expected: str
) -> None:
    """plan_file blamed its arguments for the config's value, as the CLI did its flags."""
    import gripwatch
    from gripwatch.errors import ConfigError

    toml = tmp_path / "c.toml"
    toml.write_text(f"[planner]\n{planner}\n")
    with pytest.raises(ConfigError) as info:
        gripwatch.plan_file(rect(tmp_path), config=toml, **kwargs)
    assert str(info.value) == expected.format(toml=toml)


def test_missing_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["plan", str(tmp_path / "nope.geojson")]) == 2
    assert "nope.geojson: file not found" in capsys.readouterr().err


def test_files_plan_cannot_read_say_what_they_are(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import os

    odd = tmp_path / "part.xyz"
    odd.write_text("solid x\n")
    os.mkfifo(tmp_path / "pipe.stl")  # reading it would wait for a writer forever
    (tmp_path / "folder.stl").mkdir()
    expected = {
        "part.xyz": "unknown file type '.xyz': expected one of .stl, .obj, .ply, .off, .glb, "
        ".gltf, .3mf, .step, .stp, .geojson, .json",
        "pipe.stl": "not a regular file",
        "folder.stl": "is a directory, not a part file",
    }
    for name, problem in expected.items():
        assert main(["plan", str(tmp_path / name)]) == 2
        assert capsys.readouterr().err == f"gripwatch: {tmp_path / name}: {problem}\n"


def test_a_misspelled_flag_shows_the_subcommands_usage(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # `plan X --jsn` printed "usage: gripwatch [-h] [--version] COMMAND ..."
    with pytest.raises(SystemExit) as stopped:
        main(["plan", str(rect(tmp_path)), "--jsn"])
    assert stopped.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("usage: gripwatch plan [-h] [--json]")
    assert err.endswith("\ngripwatch plan: error: unrecognized arguments: --jsn\n")
    with pytest.raises(SystemExit) as stopped:  # an unknown flag before the command is main's
        main(["--jsn", "plan", str(rect(tmp_path))])
    assert stopped.value.code == 2
    assert capsys.readouterr().err == (
        "usage: gripwatch [-h] [--version] COMMAND ...\n"
        "gripwatch: error: unrecognized arguments: --jsn\n"
    )
