"""The viewer layout gripwatch sends with every recording.

Per part, one screen with nothing to drag::

    +----------------------------+----------------------------+
    |  slice (plane, 2D)         |  part (3D)                 |
    |                            |                            |
    +--------------+-------------+--------------+-------------+
    |  summary     | grips       | friction     | com dist.   |
    +--------------+-------------+--------------+-------------+

With several parts (a watcher session) each part gets such a screen in its own tab, up to
``MAX_TABS`` parts; a recording with more parts switches to one screen over all of them. The
time panel starts on the ``revision`` timeline, following the newest revision.
"""

from __future__ import annotations

from collections.abc import Sequence

from gripwatch.entities import PartPaths
from gripwatch.rerun_env import rrb

__all__ = ["MAX_TABS", "METRICS", "default_blueprint", "part_layout"]

# Parts that get a tab of their own; a recording with more shows one screen over all parts.
MAX_TABS = 8

# entity name under /<part>/metrics -> (plot title, series name)
METRICS: dict[str, tuple[str, str]] = {
    "grips": ("grips", "number of grips"),
    "best_friction_use": ("friction", "best friction_use"),
    "best_mu_required": ("friction", "best mu_required"),
    "best_delta": ("com distance", "best delta"),
}


def part_layout(part: str | None) -> rrb.Container:
    """The screen of one part (``part`` = sanitized name), or of the whole tree when None.

    The whole-tree screen is what a recording starts with, before its first part arrives.
    """
    if part is None:
        return rrb.Vertical(
            rrb.Horizontal(
                rrb.Spatial2DView(name="slice (plane)", origin="/"),
                rrb.Spatial3DView(name="part (3D)", origin="/"),
            ),
            rrb.Horizontal(
                rrb.TextDocumentView(name="summary", origin="/"),
                rrb.TimeSeriesView(name="metrics", origin="/"),
            ),
            row_shares=[3.0, 2.0],
            name="gripwatch",
        )
    paths = PartPaths(root=f"/{part}")

    def plot(title: str) -> rrb.TimeSeriesView:
        names = [n for n, (t, _) in METRICS.items() if t == title]
        return rrb.TimeSeriesView(
            name=title, origin=paths.metrics, contents=[f"+ $origin/{n}" for n in names]
        )

    top = rrb.Horizontal(
        # Origin at the part root: the y flip logged on /<part>/plane then applies.
        rrb.Spatial2DView(name="slice (plane)", origin=paths.root, contents=f"+ {paths.plane}/**"),
        rrb.Spatial3DView(name="part (3D)", origin=paths.world),
    )
    bottom = rrb.Horizontal(
        rrb.TextDocumentView(name="summary", origin=paths.summary),
        plot("grips"),
        plot("friction"),
        plot("com distance"),
        column_shares=[2.0, 1.0, 1.0, 1.0],
    )
    return rrb.Vertical(top, bottom, row_shares=[3.0, 2.0], name=part)


def default_blueprint(parts: Sequence[str]) -> rrb.Blueprint:
    """The layout for a recording that has logged ``parts`` so far (sanitized names).

    No part yet: one screen over the whole tree. One part: its screen. Several: a tab each.
    """
    if not parts:
        root: rrb.Container = part_layout(None)
    elif len(parts) == 1:
        root = part_layout(parts[0])
    else:
        root = rrb.Tabs(*[part_layout(p) for p in parts], active_tab=len(parts) - 1)
    return rrb.Blueprint(
        root,
        rrb.TimePanel(timeline="revision", play_state="following"),
        collapse_panels=False,
    )
