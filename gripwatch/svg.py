"""A static picture of one plan, as SVG: for reports, CI artifacts and the README.

The picture shows the slice (material filled, holes dashed), the com, the top N grips
(axis, the two jaws, contacts, label), the friction cones at their contacts and the
accessibility cones of perturbed grips — the same :func:`gripwatch.drawing.plan_drawing`
the viewer uses, so both agree.

Geometry is written in plane coordinates inside ``<g id="plane" transform="scale(1,-1)">``,
so +y points up on screen and every coordinate in the file is the plan's own: the axis line
of grip *k* (``<g class="grip" id="grip-k">``) runs from ``p`` to ``q`` exactly. Text is
drawn outside the flipped group (at ``(x, -y)``) so it is not mirrored.
"""

from __future__ import annotations

import contextlib
import os
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from gripwatch.drawing import HOLE_RGB, GripDrawing, PlanDrawing, plan_drawing
from gripwatch.errors import GripwatchError
from gripwatch.write_probe import make_folders, probe_writable

__all__ = ["SVG_NS", "SvgWriteError", "check_svg_target", "render_svg", "write_svg"]

SVG_NS = "http://www.w3.org/2000/svg"
_WIDTH_PX = 900  # rendered width; strokes and text are sized for it
_MARGIN = 0.06  # of scale, around everything drawn
_FONT = 0.028  # of scale
_CHAR_WIDTH = 0.56  # of the font size: the usual width of a sans-serif character


class _Pen:
    """Stroke widths and dash lengths in user units (plane units), from screen pixels.

    Presentation attributes in user units render the same in browsers, GitHub, Inkscape
    and librsvg; CSS ``vector-effect`` and unitless lengths in CSS do not.
    """

    def __init__(self, units_per_px: float) -> None:
        self.u = units_per_px

    def px(self, n: float) -> str:
        return _f(n * self.u)

    def dash(self, on: float, off: float) -> str:
        return f"{self.px(on)} {self.px(off)}"


ET.register_namespace("", SVG_NS)


class SvgWriteError(GripwatchError, OSError):
    """The picture could not be written: the file and the problem."""

    def __init__(self, path: str | Path, problem: str) -> None:
        self.path = str(path)
        self.problem = problem
        super().__init__(f"{self.path}: cannot write the picture: {problem}")


def _f(value: float) -> str:
    """Full precision: a coordinate in the picture is the plan's own number."""
    return repr(float(value))


def _rgb(color: tuple[int, int, int]) -> str:
    return "#{:02x}{:02x}{:02x}".format(*color)


def _el(parent: ET.Element, tag: str, **attrs: str) -> ET.Element:
    return ET.SubElement(
        parent, f"{{{SVG_NS}}}{tag}", {k.rstrip("_").replace("_", "-"): v for k, v in attrs.items()}
    )


def _path_d(rings: Iterable[np.ndarray]) -> str:
    parts = []
    for ring in rings:
        pts = " L ".join(f"{_f(x)} {_f(y)}" for x, y in ring[:-1])
        parts.append(f"M {pts} Z")
    return " ".join(parts)


def _outline_paths(
    parent: ET.Element, outlines: Iterable[np.ndarray], css_class: str, **attrs: str
) -> None:
    """One ``<path>`` per closed outline, so a reader can pick out (and count) each one."""
    for outline in outlines:
        _el(parent, "path", class_=css_class, d=_path_d([outline]), **attrs)


def _segment(
    parent: ET.Element, start: np.ndarray, end: np.ndarray, css_class: str, **attrs: str
) -> None:
    """A ``<line>`` from plane point ``start`` to ``end``, at full precision."""
    _el(
        parent,
        "line",
        class_=css_class,
        x1=_f(start[0]),
        y1=_f(start[1]),
        x2=_f(end[0]),
        y2=_f(end[1]),
        **attrs,
    )


def _label_layout(g: GripDrawing, font: float) -> tuple[str, float, float, np.ndarray]:
    """(text-anchor, baseline x, baseline y, box corners (2, 2)) of a grip label.

    The text starts at the label point and runs away from the part: to the right or left
    of it for a mostly horizontal axis, above or below it for a mostly vertical one.
    """
    x, y = float(g.label_xy[0]), float(g.label_xy[1])
    width = _CHAR_WIDTH * font * len(g.label)
    dx, dy = float(g.label_dir[0]), float(g.label_dir[1])
    if abs(dx) >= abs(dy):
        anchor = "start" if dx > 0 else "end"
        left = x if dx > 0 else x - width
        base = y - 0.35 * font
    else:
        anchor, left = "middle", x - 0.5 * width
        base = y if dy > 0 else y - font
    box = np.array([[left, base], [left + width, base + font]])
    return anchor, x, base, box


def _extent(d: PlanDrawing, font: float) -> tuple[float, float, float, float]:
    pts = [*d.outers, *d.holes, d.com[None, :]]
    for g in d.shown:
        pts += [g.jaw_origins, _label_layout(g, font)[3], *g.friction_cones, *g.access_cones]
    allp = np.vstack(pts)
    m = _MARGIN * d.scale
    lo, hi = allp.min(axis=0) - m, allp.max(axis=0) + m
    return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])


def _grip(parent: ET.Element, g: GripDrawing, pen: _Pen) -> None:
    color = _rgb(g.color)
    group = _el(
        parent,
        "g",
        class_="grip",
        id=f"grip-{g.rank}",
        data_rank=str(g.rank),
        data_p=f"{_f(g.p[0])} {_f(g.p[1])}",
        data_q=f"{_f(g.q[0])} {_f(g.q[1])}",
        data_perturbed="true" if g.perturbed else "false",
        stroke=color,
        fill=color,
        stroke_linecap="round",
        stroke_linejoin="round",
    )
    _outline_paths(
        group, g.friction_cones, "friction-cone", fill_opacity="0.18", stroke_width=pen.px(1.0)
    )
    _outline_paths(
        group,
        g.access_cones,
        "access-cone",
        fill_opacity="0.10",
        stroke_width=pen.px(1.0),
        stroke_dasharray=pen.dash(3, 2),
    )
    _segment(group, g.p, g.q, "axis", stroke_width=pen.px(2.2))
    for origin, vector in zip(g.jaw_origins, g.jaw_vectors, strict=True):
        _segment(
            group,
            origin,
            origin + vector,
            "jaw",
            stroke_width=pen.px(4.0),
            marker_end=f"url(#jaw-{g.rank})",
        )
    for c in (g.p, g.q):
        _el(
            group,
            "circle",
            class_="contact",
            cx=_f(c[0]),
            cy=_f(c[1]),
            r=pen.px(3.5),
            stroke="none",
        )


def _header(result: Mapping[str, Any], d: PlanDrawing) -> str:
    name = str((result.get("part") or {}).get("name") or "part")
    if d.grips_total:
        verdict = (
            f"grippable: {d.grips_total} grip{'s' if d.grips_total != 1 else ''}, "
            f"top {len(d.shown)} shown"
        )
    else:
        verdict = "not grippable"
    mu = (result.get("params") or {}).get("mu")
    extra = f", mu {mu:g}" if isinstance(mu, int | float) else ""
    return f"{name} — {verdict} ({result.get('units', '')}{extra})"


def _label(
    parent: ET.Element, text: str, x: float, y: float, color: str, pen: _Pen, **attrs: str
) -> None:
    """Text at plane (x, y), drawn unflipped, with a white halo so it reads over lines."""
    _el(
        parent,
        "text",
        x=_f(x),
        y=_f(-y),
        fill=color,
        stroke="#ffffff",
        stroke_width=pen.px(3.0),
        paint_order="stroke",
        stroke_linejoin="round",
        **attrs,
    ).text = text


def render_svg(result: dict[str, Any], *, top_n: int = 5) -> str:
    """The picture of one plan as an SVG document (text). ``result`` is only read.

    Raises
    ------
    ResultFormatError
        when the result does not follow docs/result-format.md.
    """
    d = plan_drawing(result, top_n=top_n)
    font = _FONT * d.scale
    header = _header(result, d)
    x0, y0, x1, y1 = _extent(d, font)
    x1 = max(x1, x0 + _CHAR_WIDTH * font * (len(header) + 2))  # the header must fit
    header_h = 2.0 * font
    w, h = x1 - x0, (y1 - y0) + header_h
    pen = _Pen(w / _WIDTH_PX)
    top = -y1 - header_h  # screen y of the header's top edge (y is flipped)
    svg = ET.Element(
        f"{{{SVG_NS}}}svg",
        {
            "version": "1.1",  # docs/rerun.md promises plain SVG 1.1
            "width": str(_WIDTH_PX),
            "height": str(max(1, round(_WIDTH_PX * h / w))),
            "viewBox": f"{_f(x0)} {_f(top)} {_f(w)} {_f(h)}",
        },
    )
    _el(svg, "title").text = header
    _el(svg, "rect", x=_f(x0), y=_f(top), width=_f(w), height=_f(h), fill="#ffffff")
    defs = _el(svg, "defs")
    for g in d.shown:
        size = pen.px(12.0)
        marker = _el(
            defs,
            "marker",
            id=f"jaw-{g.rank}",
            viewBox="0 0 10 10",
            refX="8",
            refY="5",
            markerWidth=size,
            markerHeight=size,
            orient="auto",
            markerUnits="userSpaceOnUse",
        )
        _el(marker, "path", d="M 0 0 L 10 5 L 0 10 z", fill=_rgb(g.color))
    plane = _el(svg, "g", id="plane", transform="scale(1,-1)")
    slice_g = _el(plane, "g", id="slice", fill="none", stroke_linejoin="round")
    _el(
        slice_g,
        "path",
        class_="material",
        fill="#e9ecef",
        fill_rule="evenodd",
        stroke="none",
        d=_path_d([*d.outers, *d.holes]),
    )
    _outline_paths(slice_g, d.outers, "ring outer", stroke="#212529", stroke_width=pen.px(1.6))
    _outline_paths(
        slice_g,
        d.holes,
        "ring hole",
        stroke=_rgb(HOLE_RGB),
        stroke_width=pen.px(1.6),
        stroke_dasharray=pen.dash(6, 3),
    )
    grips_g = _el(plane, "g", id="grips")
    for g in reversed(d.shown):  # rank 1 drawn last, on top
        _grip(grips_g, g, pen)
    _el(
        plane,
        "circle",
        id="com",
        class_="com",
        cx=_f(d.com[0]),
        cy=_f(d.com[1]),
        r=pen.px(5.0),
        fill="#d62728",
        stroke="#ffffff",
        stroke_width=pen.px(1.5),
    )
    labels = _el(
        svg, "g", id="labels", font_size=_f(font), font_family="Helvetica, Arial, sans-serif"
    )
    _el(
        labels,
        "text",
        class_="header",
        x=_f(x0 + 0.5 * font),
        y=_f(top + 1.4 * font),
        font_weight="bold",
        fill="#212529",
    ).text = header
    _label(
        labels,
        "com",
        float(d.com[0]) + 0.5 * font,
        float(d.com[1]) + 0.4 * font,
        "#d62728",
        pen,
        class_="com-label",
    )
    for g in d.shown:
        anchor, x, base, _ = _label_layout(g, font)
        _label(
            labels,
            g.label,
            x,
            base,
            _rgb(g.color),
            pen,
            class_="grip-label",
            data_rank=str(g.rank),
            text_anchor=anchor,
        )
    ET.indent(svg)
    return ET.tostring(svg, encoding="unicode", xml_declaration=False) + "\n"


def write_svg(result: dict[str, Any], path: str | Path, *, top_n: int = 5) -> None:
    """Write :func:`render_svg` to ``path`` (UTF-8), creating its folder if needed.

    Raises
    ------
    ResultFormatError
        when the result does not follow docs/result-format.md.
    SvgWriteError
        when the file cannot be written.
    """
    text = render_svg(result, top_n=top_n)
    target = Path(path)
    try:
        make_folders(target.parent)
        target.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise SvgWriteError(target, exc.strerror or str(exc)) from exc


def check_svg_target(path: str | Path) -> None:
    """Refuse, before any planning, a picture that :func:`write_svg` could not write.

    A folder is refused, whether it exists or is only named so (``pictures/``: pathlib
    drops the slash, and a file named like the folder was written). The file is probed
    as written (:func:`gripwatch.write_probe.probe_writable`); folders made for the probe
    are removed again, so nothing is left behind when the planning then fails.

    Raises
    ------
    SvgWriteError
        naming the path as given and the problem.
    """
    target = Path(path)
    if target.is_dir():
        raise SvgWriteError(path, "is a folder; give a file name for the picture")
    if os.path.basename(os.fspath(path)) in ("", ".", ".."):
        raise SvgWriteError(path, "names a folder; give a file name for the picture")
    made = _missing_folders(target.parent)
    try:
        make_folders(target.parent)
        probe_writable(target)
    except OSError as exc:
        raise SvgWriteError(path, exc.strerror or str(exc)) from exc
    finally:
        for folder in made:  # deepest first
            with contextlib.suppress(OSError):
                folder.rmdir()


def _missing_folders(folder: Path) -> list[Path]:
    """``folder`` and those of its parents that do not exist yet, deepest first."""
    missing = []
    while not os.path.lexists(folder) and folder != folder.parent:
        missing.append(folder)
        folder = folder.parent
    return missing
