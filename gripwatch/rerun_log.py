"""Every plan and every failed revision goes to rerun through this module.

``gripwatch plan``, the watcher and replay all hold one :class:`PlanLogger` per
:class:`~gripwatch.sinks.Recording` and call :meth:`PlanLogger.log_plan` once per revision.
The entity tree is drawn in docs/rerun.md. What scrubbing shows: every entity is logged
again at every revision (empty when a revision has none of it), so the timeline at revision
*k* shows revision *k* exactly; a failed revision logs only its error and summary, so the
last good geometry stays on screen.

Two timelines: ``revision`` (the part's sequence number) and ``saved_at`` (the file's save
time), so live logging, replay and the MCAP history line up.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from gripwatch.blueprint import METRICS
from gripwatch.changes import bests
from gripwatch.drawing import (
    HOLE_RGB,
    PlanDrawing,
    ResultFormatError,
    part_from_plane,
    plan_drawing,
)
from gripwatch.entities import PartPaths, drawing_paths, sanitize_part_name
from gripwatch.grip_table import grips_values, plan_values
from gripwatch.rerun_env import rr
from gripwatch.rerun_mesh import Mesh, mesh_arrays
from gripwatch.sinks import Recording
from gripwatch.summary import error_markdown, summary_markdown

__all__ = ["PlanLogger"]

SLICE_COLOR = (225, 225, 225)  # light on the viewer's dark background
HOLE_COLOR = HOLE_RGB
COM_COLOR = (220, 30, 30)
MESH_COLOR = (170, 175, 185, 110)  # translucent, so the slice inside stays visible
_UP = {
    "x": rr.ViewCoordinates.RIGHT_HAND_X_UP,
    "y": rr.ViewCoordinates.RIGHT_HAND_Y_UP,
    "z": rr.ViewCoordinates.RIGHT_HAND_Z_UP,
}
# parent_from_plane for the 2D view: rerun's 2D views draw +y down, the plane frame has +y up.
_FLIP_Y = [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]
_SERIES_COLORS = {
    "grips": (90, 90, 90),
    "best_friction_use": (44, 160, 44),
    "best_mu_required": (255, 127, 14),
    "best_delta": (31, 119, 180),
}

def _int_arg(name: str, value: object, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < minimum:
        raise ResultFormatError(name, f"expected a whole number >= {minimum}, got {value!r}")
    return int(value)


@dataclass(frozen=True, slots=True)
class _Layer:
    """One drawn entity below a drawing base, in plane coordinates (2D points)."""

    key: str  # name in drawing_paths()
    kind: str  # "strips", "points" or "arrows"
    data: list[npt.NDArray[np.float64]]  # strips: one (k, 2) array each; points/arrows: one
    colors: npt.NDArray[np.uint8]  # (n, 3), one per strip / point / arrow
    radius_ui: float
    order: float  # 2D draw order: slice < cones < grips < com
    labels: list[str] | None = None
    vectors: npt.NDArray[np.float64] | None = None  # arrows only, (n, 2)


def _rgb(colors: list[tuple[int, int, int]]) -> npt.NDArray[np.uint8]:
    return np.array(colors, dtype=np.uint8).reshape(-1, 3)


def _layers(d: PlanDrawing) -> list[_Layer]:
    g = d.shown
    per_grip = [s.color for s in g]
    per_contact = [c for s in g for c in (s.color, s.color)]
    access = [(c, s.color) for s in g for c in s.access_cones]
    pts = np.array([[s.p, s.q] for s in g]).reshape(-1, 2)
    return [
        _Layer("outer", "strips", list(d.outers), _rgb([SLICE_COLOR] * len(d.outers)), 2.0, 10),
        _Layer("holes", "strips", list(d.holes), _rgb([HOLE_COLOR] * len(d.holes)), 2.0, 10),
        _Layer(
            "friction",
            "strips",
            [c for s in g for c in s.friction_cones],
            _rgb(per_contact),
            1.0,
            20,
        ),
        _Layer("access", "strips", [c for c, _ in access], _rgb([c for _, c in access]), 1.0, 20),
        _Layer("axes", "strips", [np.array([s.p, s.q]) for s in g], _rgb(per_grip), 2.0, 30),
        _Layer("contacts", "points", [pts], _rgb(per_contact), 4.0, 30),
        # Labels sit beyond a jaw, off the slice and off the com.
        _Layer(
            "labels",
            "points",
            [np.array([s.label_xy for s in g]).reshape(-1, 2)],
            _rgb(per_grip),
            1.0,
            30,
            labels=[s.label for s in g],
        ),
        _Layer(
            "jaws",
            "arrows",
            [np.array([s.jaw_origins for s in g]).reshape(-1, 2)],
            _rgb(per_contact),
            2.0,
            30,
            vectors=np.array([s.jaw_vectors for s in g]).reshape(-1, 2),
        ),
        _Layer("com", "points", [d.com.reshape(1, 2)], _rgb([COM_COLOR]), 5.0, 40, labels=["com"]),
    ]


def _pad3(points: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    return np.hstack([points, np.zeros((len(points), 1))])


def _archetype(layer: _Layer, *, three_d: bool) -> rr.AsComponents:
    """The rerun archetype of a layer: 2D as is, or 3D at z = 0 of the slice plane."""
    radii = rr.Radius.ui_points(layer.radius_ui)
    show = True if layer.labels else None
    if layer.kind == "strips":
        if three_d:
            return rr.LineStrips3D([_pad3(x) for x in layer.data], colors=layer.colors, radii=radii)
        return rr.LineStrips2D(layer.data, colors=layer.colors, radii=radii, draw_order=layer.order)
    positions = layer.data[0]
    if layer.kind == "points":
        if three_d:
            return rr.Points3D(
                _pad3(positions),
                colors=layer.colors,
                radii=radii,
                labels=layer.labels,
                show_labels=show,
            )
        return rr.Points2D(
            positions,
            colors=layer.colors,
            radii=radii,
            draw_order=layer.order,
            labels=layer.labels,
            show_labels=show,
        )
    vectors = layer.vectors if layer.vectors is not None else np.zeros_like(positions)
    if three_d:
        return rr.Arrows3D(
            origins=_pad3(positions), vectors=_pad3(vectors), colors=layer.colors, radii=radii
        )
    return rr.Arrows2D(
        origins=positions, vectors=vectors, colors=layer.colors, radii=radii, draw_order=layer.order
    )


def _log_drawing(
    rec: rr.RecordingStream, base: str, layers: list[_Layer], *, three_d: bool
) -> None:
    """Every layer below ``base`` (empty layers too: they clear the previous revision's)."""
    paths = drawing_paths(base)
    for layer in layers:
        rec.log(paths[layer.key], _archetype(layer, three_d=three_d))


class PlanLogger:
    """Logs plan results of any number of parts into one :class:`Recording`.

    Thread-safe: calls from several threads are serialized (rerun's time cursor is
    per thread, so each call sets both timelines itself).

    Part names are sanitized (:func:`gripwatch.entities.sanitize_part_name`); when two
    different names sanitize alike in one recording, the later one gets ``_2``, ``_3``....
    """

    def __init__(self, recording: Recording, *, top_n: int = 5) -> None:
        self.recording = recording
        self.top_n = _int_arg("top_n", top_n, 0)
        self._lock = threading.Lock()
        self._roots: dict[str, str] = {}
        self._last_good: dict[str, tuple[int, str]] = {}
        self._mesh_logged: set[str] = set()

    def paths(self, part_name: str) -> PartPaths:
        """The entity paths of a part in this recording."""
        with self._lock:
            return PartPaths(root=f"/{self._root(part_name)}")

    def _root(self, part_name: str) -> str:
        if part_name not in self._roots:
            base = sanitize_part_name(part_name)
            taken = set(self._roots.values())
            name, n = base, 1
            while name in taken:
                n += 1
                name = f"{base}_{n}"
            self._roots[part_name] = name
        return self._roots[part_name]

    def _begin(self, part: str, revision: int, saved_at_ns: int) -> PartPaths:
        """Register the part (layout, static entities) and set both timelines."""
        self.recording.check_open()
        paths = PartPaths(root=f"/{part}")
        rec = self.recording.rec
        if part not in self.recording.parts:
            self.recording.show_part(part)
            rec.log(paths.plane, rr.Transform3D(mat3x3=_FLIP_Y), static=True)
            for name, color in _SERIES_COLORS.items():
                label = METRICS[name][1]
                rec.log(
                    paths.metric(name),
                    rr.SeriesLines(colors=color, names=label),
                    rr.SeriesPoints(colors=color, names=label, marker_sizes=3.0),
                    static=True,
                )
        rec.set_time("revision", sequence=revision)
        rec.set_time("saved_at", timestamp=np.datetime64(saved_at_ns, "ns"))
        return paths

    def log_plan(
        self,
        result: dict[str, Any],
        *,
        revision: int,
        saved_at_ns: int,
        mesh: Mesh | None = None,
        previous: dict[str, Any] | None = None,
        note: str = "",
    ) -> None:
        """Log one revision of a part; flushed to every sink before returning.

        Parameters
        ----------
        result : the plan result (docs/result-format.md); only read, never changed.
        revision : the part's revision number (>= 0), the ``revision`` timeline.
        saved_at_ns : the file's save time, ns since the Unix epoch (``saved_at``).
        mesh : (vertices (n, 3) float, faces (m, 3) int) in part coordinates, if known.
        previous : the part's previous result, for "what changed" in the summary.
        note : a line under the summary's title (replay: the revision's number in its
            session, when the timeline's differs).

        Raises
        ------
        ResultFormatError
            when the result or the mesh does not follow the format (nothing is logged then).
        RecordingClosedError
            when the recording was closed.
        """
        revision = _int_arg("revision", revision, 0)
        saved_at_ns = _int_arg("saved_at_ns", saved_at_ns, 0)
        # Everything that can fail is computed before the first row is logged.
        drawing = plan_drawing(result, top_n=self.top_n)
        world_from_plane = part_from_plane(result)
        arrays = mesh_arrays(mesh) if mesh is not None else None
        summary = summary_markdown(
            result,
            revision=revision,
            saved_at_ns=saved_at_ns,
            previous=previous,
            top_n=self.top_n,
            note=note,
        )
        grips = grips_values(result)
        plan = plan_values(result)
        best = bests(result)
        part_info = result.get("part") or {}
        up = _UP.get(str(part_info.get("up_axis", "z")), _UP["z"])
        with self._lock:
            part = self._root(str(part_info.get("name") or "part"))
            paths = self._begin(part, revision, saved_at_ns)
            rec = self.recording.rec
            rec.log(paths.world, up, static=True)  # the eye reads it once, at the start
            if arrays is not None:
                vertices, faces, normals = arrays
                rec.log(
                    paths.mesh,
                    rr.Mesh3D(
                        vertex_positions=vertices,
                        triangle_indices=faces,
                        vertex_normals=normals,
                        albedo_factor=MESH_COLOR,
                    ),
                )
                self._mesh_logged.add(part)
            elif part in self._mesh_logged:
                rec.log(paths.mesh, rr.Clear(recursive=False))  # no stale mesh on screen
            rec.log(
                paths.world_plane,
                rr.Transform3D(
                    translation=world_from_plane[:3, 3], mat3x3=world_from_plane[:3, :3]
                ),
            )
            layers = _layers(drawing)
            _log_drawing(rec, paths.world_plane, layers, three_d=True)
            _log_drawing(rec, paths.plane, layers, three_d=False)
            rec.log(paths.grips, grips)
            rec.log(paths.plan, plan)
            rec.log(paths.summary, rr.TextDocument(summary, media_type=rr.MediaType.MARKDOWN))
            rec.log(paths.metric("grips"), rr.Scalars(float(best.grips)))
            for name in ("friction_use", "mu_required", "delta"):
                value = getattr(best, name)
                if value is not None:  # no grip, no best value: no point, not a fake zero
                    rec.log(paths.metric(f"best_{name}"), rr.Scalars(float(value)))
            self.recording.flush()
            self._last_good[part] = (revision, summary)

    def log_error(
        self,
        *,
        part_name: str,
        path: str,
        stage: str,
        message: str,
        revision: int,
        saved_at_ns: int,
        note: str = "",
    ) -> None:
        """Log a revision that failed: an error line and a summary saying so.

        The geometry, grips and metrics of the last good revision stay as they are, so
        the views keep showing it; the summary names that revision.
        """
        revision = _int_arg("revision", revision, 0)
        saved_at_ns = _int_arg("saved_at_ns", saved_at_ns, 0)
        with self._lock:
            part = self._root(part_name)
            paths = self._begin(part, revision, saved_at_ns)
            rec = self.recording.rec
            rec.log(
                paths.errors,
                rr.TextLog(
                    f"revision {revision}: {path}: {stage}: {message}", level=rr.TextLogLevel.ERROR
                ),
            )
            text = error_markdown(
                part_name=part_name,
                path=path,
                stage=stage,
                message=message,
                revision=revision,
                saved_at_ns=saved_at_ns,
                last_good=self._last_good.get(part),
                note=note,
            )
            rec.log(paths.summary, rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN))
            self.recording.flush()
