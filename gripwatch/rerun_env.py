"""rerun, imported with its one warning about a watcher's recording silenced.

The watcher writes its ``.rrd`` without a footer (``gripwatch.sinks``: the footer's
index lives in memory until the file is closed), and rerun warns about that on stderr
each time, in a line a part designer cannot act on. rerun reads its log filter
(``RUST_LOG``) once, when it is first imported, so every gripwatch module imports it
from here. A ``RUST_LOG`` the user set is left alone; otherwise the filter is rerun's
own default (warnings) without that one line, and it is taken out of the environment
again, so that a viewer gripwatch starts keeps its own default.
"""

from __future__ import annotations

import os

_QUIET = "warn,re_log_encoding::rrd::file_sink=error"

_ours = "RUST_LOG" not in os.environ
if _ours:
    os.environ["RUST_LOG"] = _QUIET
try:
    import rerun as rr
    import rerun.blueprint as rrb
finally:
    if _ours:
        os.environ.pop("RUST_LOG", None)

__all__ = ["rr", "rrb"]
