"""Part names made safe for rerun entity paths."""

from __future__ import annotations

import re

import rerun as rr
from hypothesis import given
from hypothesis import strategies as st

from gripwatch.entities import PartPaths, sanitize_part_name


def test_examples() -> None:
    assert sanitize_part_name("bracket") == "bracket"
    assert sanitize_part_name("Bracket v2.1") == "Bracket_v2_1"
    assert sanitize_part_name("Halterung_groß/äußere") == "Halterung_gross_aussere"
    assert sanitize_part_name("__properties") == "properties"
    assert sanitize_part_name("-x-") == "-x-"
    assert sanitize_part_name("") == "part"
    assert sanitize_part_name("???") == "part"
    assert PartPaths.of("a b").world_plane == "/a_b/world/plane"


@given(st.text(max_size=40))
def test_any_name_gives_one_plain_path_part(name: str) -> None:
    safe = sanitize_part_name(name)
    assert re.fullmatch(r"[0-9A-Za-z-][0-9A-Za-z_-]*[0-9A-Za-z-]|[0-9A-Za-z-]", safe)
    # rerun would not need to escape it: it is one entity path part as written.
    assert rr.escape_entity_path_part(safe) == safe
    assert sanitize_part_name(safe) == safe
