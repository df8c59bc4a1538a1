"""What the watcher could not look at, said once while it stays so.

Keys are paths below the watched folder: files as ``left/bracket.stl``, folders with a
trailing ``/`` (``left/``, and ``/`` for the watched folder itself).
"""

from __future__ import annotations

__all__ = ["Unseen"]


class Unseen:
    """The files and folders already said to be out of sight."""

    def __init__(self) -> None:
        self._noted: set[str] = set()

    def file_refused(self, key: str, reason: str) -> str | None:
        """The note for a file that cannot be looked at, or None when it was said."""
        if key in self._noted:
            return None
        self._noted.add(key)
        return f"cannot look at {key}: {reason}"

    def file_seen(self, key: str) -> None:
        self._noted.discard(key)

    def folders_refused(self, under: str, refused: list[tuple[str, str]]) -> list[tuple[str, str]]:
        """The notes ``(folder key, text)`` for the folders a scan of ``under`` could not
        list. A folder listed by this scan is forgotten, so it is said again if it is
        refused later; when ``under`` itself was refused nothing under it was listed, and
        every note is kept."""
        inside = f"{under}/" if under else ""
        now_refused = {f"{dkey}/" for dkey, _ in refused}
        if f"{under}/" not in now_refused:
            for noted in [k for k in self._noted if k.endswith("/")]:
                if noted.startswith(inside) and noted not in now_refused:
                    self._noted.discard(noted)
        notes = []
        for dkey, reason in refused:
            if f"{dkey}/" not in self._noted:
                self._noted.add(f"{dkey}/")
                where = f"{dkey}/" if dkey else "the watched folder"
                text = f"cannot look into {where}: {reason}; its parts are not watched"
                notes.append((dkey, text))
        return notes
