"""The SVG picture, parsed as XML: slice, com, one element per shown grip, cones, y up."""

from __future__ import annotations

import copy
import json
import math
import re
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rrd_readback import load_result

from gripwatch.drawing import CONE_FRACTION, ResultFormatError
from gripwatch.svg import SVG_NS, SvgWriteError, render_svg, write_svg

NS = {"s": SVG_NS}


def parse(result: dict[str, Any], *, top_n: int = 5) -> ET.Element:
    return ET.fromstring(render_svg(result, top_n=top_n))


def path_points(d: str) -> list[list[tuple[float, float]]]:
    """Subpaths of an ``M x y L x y ... Z`` path as lists of points."""
    out = []
    for sub in d.split("Z"):
        nums = [float(v) for v in re.findall(r"-?\d+(?:\.\d*)?(?:e[-+]?\d+)?", sub)]
        if nums:
            out.append(list(zip(nums[::2], nums[1::2], strict=True)))
    return out


def by_class(root: ET.Element, tag: str, cls: str) -> list[ET.Element]:
    return [e for e in root.iter(f"{{{SVG_NS}}}{tag}") if cls in e.get("class", "").split()]


def test_the_picture_says_it_is_svg_1_1() -> None:
    # docs/rerun.md calls it plain SVG 1.1; the root element did not say so
    text = render_svg(load_result("rectangle"))
    assert text.startswith('<svg xmlns="http://www.w3.org/2000/svg" version="1.1" width="900" ')


def test_the_docs_pictures_are_what_the_renderer_draws() -> None:
    docs = Path(__file__).resolve().parents[1] / "docs" / "images"
    shown = (docs / "slotted_block.svg").read_text(encoding="utf-8")
    assert render_svg(load_result("slotted_block"), top_n=5) == shown


@pytest.mark.parametrize("name", ["rectangle", "plate_hole", "slotted_block"])
def test_slice_rings_are_drawn_exactly(name: str) -> None:
    result = load_result(name)
    root = parse(result)
    rings = result["slice"]["rings"]
    outers = [r["points"] for r in rings if r["kind"] == "outer"]
    holes = [r["points"] for r in rings if r["kind"] == "hole"]
    drawn_outer = [path_points(e.get("d", ""))[0] for e in by_class(root, "path", "outer")]
    drawn_holes = [path_points(e.get("d", ""))[0] for e in by_class(root, "path", "hole")]
    assert drawn_outer == [[tuple(p) for p in ring] for ring in outers]
    assert drawn_holes == [[tuple(p) for p in ring] for ring in holes]
    (material,) = by_class(root, "path", "material")
    assert material.get("fill-rule") == "evenodd"  # holes are not filled
    assert len(path_points(material.get("d", ""))) == len(rings)
    com = root.find(".//s:circle[@id='com']", NS)
    assert com is not None
    assert (float(com.get("cx", "nan")), float(com.get("cy", "nan"))) == tuple(
        result["slice"]["com"]
    )


@pytest.mark.parametrize(
    ("name", "top_n"),
    [("slotted_block", 5), ("slotted_block", 2), ("rectangle", 5), ("plate_hole", 0)],
)
def test_one_element_per_shown_grip_at_its_contacts(name: str, top_n: int) -> None:
    result = load_result(name)
    root = parse(result, top_n=top_n)
    shown = result["grips"][:top_n]
    groups = by_class(root, "g", "grip")
    assert sorted(g.get("id", "") for g in groups) == sorted(f"grip-{g['rank']}" for g in shown)
    for grip in shown:
        group = root.find(f".//s:g[@id='grip-{grip['rank']}']", NS)
        assert group is not None
        (axis,) = by_class(group, "line", "axis")
        ends = [
            (float(axis.get(k + "1", "nan")), float(axis.get(k + "2", "nan"))) for k in ("x", "y")
        ]
        assert (ends[0][0], ends[1][0]) == tuple(grip["p"])
        assert (ends[0][1], ends[1][1]) == tuple(grip["q"])
        contacts = {
            (float(c.get("cx", "nan")), float(c.get("cy", "nan")))
            for c in by_class(group, "circle", "contact")
        }
        assert contacts == {tuple(grip["p"]), tuple(grip["q"])}
        jaws = by_class(group, "line", "jaw")
        tips = {(float(j.get("x2", "nan")), float(j.get("y2", "nan"))) for j in jaws}
        assert len(jaws) == 2 and all(
            any(math.dist(t, tuple(c)) < 1e-9 for t in tips) for c in (grip["p"], grip["q"])
        )
    labels = [t.text for t in by_class(root, "text", "grip-label")]
    assert labels == [f"#{g['rank']} μ={g['mu_required']:.3g} δ={g['delta']:.3g} mm" for g in shown]


def test_y_points_up() -> None:
    result = load_result("slotted_block")
    root = parse(result)
    plane = root.find("s:g[@id='plane']", NS)
    assert plane is not None and plane.get("transform") == "scale(1,-1)"
    # Every contact, flipped, lies inside the viewBox; unflipped the top ones would not.
    x0, y0, w, h = (float(v) for v in root.get("viewBox", "").split())
    for grip in result["grips"]:
        for x, y in (grip["p"], grip["q"]):
            assert x0 <= x <= x0 + w and y0 <= -y <= y0 + h
    top = max(g["q"][1] for g in result["grips"])
    assert not y0 <= top <= y0 + h
    # Text is drawn unflipped, at the flipped coordinates.
    assert root.find("s:g[@id='plane']//s:text", NS) is None
    com_label = by_class(root, "text", "com-label")[0]
    assert float(com_label.get("y", "nan")) < 0 < result["slice"]["com"][1]


def test_friction_and_accessibility_cones() -> None:
    result = load_result("slotted_block")
    root = parse(result, top_n=4)
    features = {f["id"]: f for f in result["features"]}
    xs = [p[0] for r in result["slice"]["rings"] for p in r["points"]]
    ys = [p[1] for r in result["slice"]["rings"] for p in r["points"]]
    length = CONE_FRACTION * math.hypot(max(xs) - min(xs), max(ys) - min(ys))
    for grip in result["grips"]:
        group = root.find(f".//s:g[@id='grip-{grip['rank']}']", NS)
        assert group is not None
        cones = by_class(group, "path", "friction-cone")
        assert len(cones) == 2
        for cone, contact, fid in zip(cones, (grip["p"], grip["q"]), grip["features"], strict=True):
            pts = np.asarray(path_points(cone.get("d", ""))[0])
            assert tuple(pts[0]) == tuple(contact)
            rays = pts[1:] - contact
            assert np.allclose(np.linalg.norm(rays, axis=1), length)
            angles = np.degrees(np.arctan2(rays[:, 1], rays[:, 0]))
            off = (angles - features[fid]["normal_deg"] + 180.0) % 360.0 - 180.0
            assert off.min() == pytest.approx(-features[fid]["half_angle_deg"], abs=1e-9)
            assert off.max() == pytest.approx(features[fid]["half_angle_deg"], abs=1e-9)
    # The perturbed pair's two cones are drawn once, with its best shown grip (rank 3).
    assert len(by_class(root, "path", "access-cone")) == 2
    group3 = root.find(".//s:g[@id='grip-3']", NS)
    assert group3 is not None and len(by_class(group3, "path", "access-cone")) == 2
    apexes = {
        tuple(path_points(e.get("d", ""))[0][0]) for e in by_class(root, "path", "access-cone")
    }
    assert apexes == {tuple(c["apex"]) for c in result["pairs"][2]["cones"]}


def test_not_grippable_and_2d_parts() -> None:
    result = load_result("plate_hole")
    result["grips"], result["grippable"] = [], False
    root = parse(result)
    assert by_class(root, "g", "grip") == []
    header = by_class(root, "text", "header")[0].text or ""
    assert "not grippable" in header and "plate with hole" in header


def test_rendering_never_changes_a_result_and_writes_files(tmp_path: Path) -> None:
    result = load_result("slotted_block")
    before = json.dumps(result, sort_keys=True)
    target = tmp_path / "pictures" / "slotted.svg"
    write_svg(result, target, top_n=3)
    assert json.dumps(result, sort_keys=True) == before
    root = ET.fromstring(target.read_text(encoding="utf-8"))
    assert len(by_class(root, "g", "grip")) == 3
    with pytest.raises(SvgWriteError, match="cannot write"):
        write_svg(result, tmp_path / "pictures" / "slotted.svg" / "x.svg")
    bad = copy.deepcopy(result)
    bad["slice"]["com"] = [float("nan"), 0.0]
    with pytest.raises(ResultFormatError, match="slice.com"):
        render_svg(bad)
