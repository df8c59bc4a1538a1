"""The watcher: plans every part saved into a CAD export folder, once per saved content.

``decisions`` holds the pure rules (debounce, stability, supersede, unchanged),
``observer`` the watchdog wiring, ``workers`` the pool of planning processes,
``service`` the loop that ties them together and ``live_view`` the terminal view.
"""

from gripwatch.watch.decisions import Change, Decider, FileSig, Timing
from gripwatch.watch.live_view import LiveView
from gripwatch.watch.paths import PathRules, part_name
from gripwatch.watch.records import ErrorRecord, EventRecord, NoteRecord, Output, PlanRecord
from gripwatch.watch.service import WatchService
from gripwatch.watch.workers import Done, Failed, WorkerPool

__all__ = [
    "Change",
    "Decider",
    "Done",
    "ErrorRecord",
    "EventRecord",
    "Failed",
    "FileSig",
    "LiveView",
    "NoteRecord",
    "Output",
    "PathRules",
    "PlanRecord",
    "Timing",
    "WatchService",
    "WorkerPool",
    "part_name",
]
