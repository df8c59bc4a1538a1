"""The rerun entity tree of one part: every path gripwatch logs, in one place.

Everything about a part lives under ``/<part>``, where ``<part>`` is the part's name made
safe for an entity path by :func:`sanitize_part_name`. docs/rerun.md draws the tree.
"""

from __future__ import annotations

import re
import unicodedata
from dataclasses import dataclass

__all__ = ["PartPaths", "drawing_paths", "sanitize_part_name"]

_UNSAFE = re.compile(r"[^0-9A-Za-z_-]+")


def sanitize_part_name(name: str) -> str:
    """The entity-path name of a part.

    Accents are folded to ASCII (``ü`` -> ``u``, ``ß`` -> ``ss``), every run of characters
    other than ``A-Z a-z 0-9 _ -`` becomes one ``_``, leading and trailing ``_`` are dropped (rerun
    reserves names starting with ``__``), and an empty result is ``part``.

    >>> sanitize_part_name("Bracket v2.1")
    'Bracket_v2_1'
    >>> sanitize_part_name("Halterung_groß/äußere")
    'Halterung_gross_aussere'
    >>> sanitize_part_name("__properties")
    'properties'
    >>> sanitize_part_name("???")
    'part'
    """
    decomposed = unicodedata.normalize("NFKD", name.replace("ß", "ss"))
    folded = decomposed.encode("ascii", "ignore").decode("ascii")
    return _UNSAFE.sub("_", folded).strip("_") or "part"


@dataclass(frozen=True, slots=True)
class PartPaths:
    """Entity paths of one part (``root`` = ``/<sanitized name>``)."""

    root: str

    @classmethod
    def of(cls, part_name: str) -> PartPaths:
        return cls(root=f"/{sanitize_part_name(part_name)}")

    # 3D, part coordinates
    @property
    def world(self) -> str:
        return f"{self.root}/world"

    @property
    def mesh(self) -> str:
        return f"{self.world}/mesh"

    @property
    def com3(self) -> str:
        return f"{self.world}/com"

    @property
    def world_plane(self) -> str:
        """Carries ``slice.part_from_plane``; everything below is in plane coordinates."""
        return f"{self.world}/plane"

    # 2D, plane coordinates
    @property
    def plane(self) -> str:
        """Carries a y flip so the 2D view shows the plane's +y up."""
        return f"{self.root}/plane"

    # data and text
    @property
    def grips(self) -> str:
        return f"{self.root}/grips"

    @property
    def plan(self) -> str:
        return f"{self.root}/plan"

    @property
    def summary(self) -> str:
        return f"{self.root}/summary"

    @property
    def errors(self) -> str:
        return f"{self.root}/errors"

    @property
    def metrics(self) -> str:
        return f"{self.root}/metrics"

    def metric(self, name: str) -> str:
        return f"{self.metrics}/{name}"


def drawing_paths(base: str) -> dict[str, str]:
    """Paths of the drawing primitives below ``base`` (``world_plane`` or ``plane``)."""
    return {
        "outer": f"{base}/slice/outer",
        "holes": f"{base}/slice/holes",
        "com": f"{base}/com",
        "axes": f"{base}/grips/axes",
        "contacts": f"{base}/grips/contacts",
        "labels": f"{base}/grips/labels",
        "jaws": f"{base}/grips/jaws",
        "friction": f"{base}/cones/friction",
        "access": f"{base}/cones/access",
    }
