"""A plan result as it travels from a planning process to the watcher: the archive's
bytes of the whole result, and a light copy of it for the views.

Every pair passing the friction test has an entry in a result, so a finely tessellated
slice has hundreds of thousands of them (a 1,238-vertex slice: 763k entries, 116 MB of
JSON), nearly all with nothing but a reason. Sent as one Python dict, the watcher took
some 4 s to unpickle it and 3 s more to encode it for the archive, while every other
part waited. So the planning process encodes the result for the archive itself, and the
watcher receives those bytes (one copy, no parsing) and a light dict: the whole result
except the pairs that carry neither a grip nor a cone, whose reasons it keeps as a tally
(``gripwatch.report.pair_reasons`` counts both). The views read only the grips, the
pairs behind them, their cones and the reasons, so they show the same from either form.
"""

from __future__ import annotations

from typing import Any

from gripwatch.archive.messages import encode
from gripwatch.report import LEFT_OUT

__all__ = ["LEFT_OUT", "split_result"]



def split_result(result: dict[str, Any]) -> tuple[dict[str, Any], bytes]:
    """``(light copy, the whole result as the archive encodes it)``.

    Raises
    ------
    ArchiveError
        when the result holds a NaN or a value JSON cannot represent (as archiving would).
    """
    whole = encode("the plan result", result)
    pairs = result.get("pairs") or []
    kept = [p for p in pairs if p.get("grips") or p.get("cones")]
    if len(kept) == len(pairs):
        return result, whole
    reasons: dict[str, int] = {}
    for p in pairs:
        if not (p.get("grips") or p.get("cones")) and p.get("reason"):
            reasons[p["reason"]] = reasons.get(p["reason"], 0) + 1
    light = {**result, "pairs": kept, LEFT_OUT: {"count": len(pairs) - len(kept),
                                                 "reasons": reasons}}
    return light, whole
