"""Which watched files are symbolic links to other watched files.

The observer reports a save to a link's target under the target's name only (inotify
watches names, not what they lead to), so the watcher asks this index which links lead
there and plans them again too.
"""

from __future__ import annotations

import os

from gripwatch.watch.paths import PathRules

__all__ = ["LinkIndex"]


class LinkIndex:
    """Link key -> the key it leads to (one hop), kept current by looks."""

    def __init__(self, rules: PathRules) -> None:
        self._rules = rules
        self._target: dict[str, str] = {}

    def look(self, key: str) -> None:
        """``key`` was just looked at: note where it leads now (it may have been re-pointed,
        or become a plain file). A link whose target was deleted is kept: it leads to the
        same name when that is made again."""
        target = self._rules.link_target(key)
        if target is None:
            self._target.pop(key, None)
        else:
            self._target[key] = target

    def forget(self, key: str) -> None:
        """``key`` is gone: forgotten unless the link itself is still there (dangling)."""
        if not os.path.islink(self._rules.path_of(key)):
            self._target.pop(key, None)

    def to(self, target: str) -> list[str]:
        """The links that lead to ``target``, directly or through other links."""
        found: list[str] = []
        todo = [target]
        while todo:
            t = todo.pop()
            for link, hop in self._target.items():
                if hop == t and link not in found and link != target:
                    found.append(link)
                    todo.append(link)
        return found
