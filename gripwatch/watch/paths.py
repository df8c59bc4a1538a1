"""Which files of the watched folder are parts, and what each part is called.

A file is watched when its extension (any case) is one of ``[watch].extensions`` and no
component of its path relative to the folder matches one of ``[watch].ignore`` (shell
patterns, case-sensitive, so ``.*`` hides both ``.part.stl`` and everything under
``.git/``). Temporary and lock files that CAD tools and editors write (``~$*``,
``*.tmp``, ``.~lock*``, ``*.part``) are ignored by the default patterns.

A file's **key** is its path relative to the watched folder, with ``/`` separators. Its
**part name** is the key without the extension: ``bracket.stl`` is the part
``bracket``, ``left/bracket.stl`` the part ``left/bracket``, so two files with the same
stem in different subfolders are two parts. Two files that differ only in their
extension (``bracket.stl`` and ``bracket.step``) are the same part: both feed its history.

A symbolic link is followed only when its target lies inside the watched folder.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from fnmatch import fnmatchcase
from pathlib import Path, PurePosixPath

from gripwatch.config import WatchSettings

__all__ = ["PathRules", "part_name"]


def part_name(key: str) -> str:
    """The part a file belongs to: its key without the extension."""
    pure = PurePosixPath(key)
    return str(pure.with_suffix("")) if pure.suffix else key


@dataclass(frozen=True, slots=True)
class PathRules:
    """Relevance and naming for one watched folder (``root`` is absolute and resolved)."""

    root: Path
    extensions: frozenset[str]
    ignore: tuple[str, ...]

    @classmethod
    def from_settings(cls, root: str | Path, watch: WatchSettings) -> PathRules:
        return cls(
            root=Path(os.path.realpath(root)),
            extensions=frozenset(e.lower() for e in watch.extensions),
            ignore=tuple(watch.ignore),
        )

    def key_of(self, path: str | os.PathLike[str]) -> str | None:
        """The key of ``path`` if it is a watched file under the root, else None."""
        raw = os.fspath(path)
        try:
            rel = os.path.relpath(raw, self.root)
        except ValueError:  # another drive (Windows)
            return None
        if rel == "." or rel.startswith(".." + os.sep) or rel == "..":
            return None
        parts = Path(rel).parts
        if os.path.splitext(parts[-1])[1].lower() not in self.extensions:
            return None
        if any(fnmatchcase(part, pat) for part in parts for pat in self.ignore):
            return None
        return PurePosixPath(*parts).as_posix()

    def dir_key(self, path: str | os.PathLike[str]) -> str | None:
        """A directory's relative path ("" for the root), or None when outside or ignored."""
        rel = os.path.relpath(os.fspath(path), self.root)
        if rel == ".":
            return ""
        if rel == ".." or rel.startswith(".." + os.sep):
            return None
        parts = Path(rel).parts
        if any(fnmatchcase(part, pat) for part in parts for pat in self.ignore):
            return None
        return PurePosixPath(*parts).as_posix()

    def path_of(self, key: str) -> Path:
        """The absolute path of a key."""
        return self.root.joinpath(*PurePosixPath(key).parts)

    def points_outside(self, key: str) -> str | None:
        """Where ``key`` really leads when that is outside the root (a link), else None."""
        path = self.path_of(key)
        real = os.path.realpath(path)
        if real == str(path):
            return None
        try:
            Path(real).relative_to(self.root)
        except ValueError:
            return real
        return None

    def link_target(self, key: str) -> str | None:
        """The key of the watched file ``key`` links to, one hop (a link to a link gives
        the middle link), or None: not a link, or not to a watched name.

        The observer reports a save to the target only, so the watcher needs this to plan
        the link again too. One hop, so that re-pointing the middle link of a chain moves
        the links before it along (``gripwatch.watch.links``).
        """
        path = self.path_of(key)
        try:
            hop = os.readlink(path)
        except OSError:  # not a link (or gone)
            return None
        # the hop's folder with its links followed (and its ".." after them), its last
        # name kept: a link to a link is one hop, a link through a folder link is not
        hop_path = os.path.join(path.parent, hop)
        folder = os.path.realpath(os.path.dirname(hop_path))
        target = self.key_of(os.path.join(folder, os.path.basename(hop_path)))
        if target is None:  # an unwatched name on the way: where the chain ends
            target = self.key_of(os.path.realpath(path))
        return target if target != key else None

    def why_not_watched(self, key: str) -> tuple[str, str] | None:
        """Why a file the observer reported is not watched after all, or None.

        Returns the key a note about it can carry and the note: a name that is not valid
        UTF-8 (no archive, recording or terminal line can carry it, so the key is ""),
        or a link that leads outside the root.
        """
        try:
            key.encode("utf-8")
        except UnicodeEncodeError:
            # Its bytes that are not UTF-8 as \xNN escapes, so the file can be found to rename.
            shown = key.encode("utf-8", "surrogateescape").decode("utf-8", "backslashreplace")
            why = "its file name is not valid UTF-8; rename it to have it watched"
            return "", f"ignored {shown}: {why}"
        outside = self.points_outside(key)
        if outside is not None:
            return key, f"ignored {key}: it links to {outside}, outside the watched folder"
        return None

    def walk(
        self, under: str = "", *, unreadable: Callable[[str, str], None] | None = None
    ) -> Iterator[str]:
        """Keys of the watched files under the directory ``under`` (links not descended).

        A folder that cannot be listed (no permission) is passed to ``unreadable`` as
        (its key, the reason); os.walk would skip it without a word.
        """
        top = self.path_of(under) if under else self.root

        def refused(exc: OSError) -> None:
            if isinstance(exc, FileNotFoundError | NotADirectoryError):
                return  # gone (or replaced) since its parent was listed: nothing to say
            dkey = self.dir_key(exc.filename) if exc.filename is not None else None
            if unreadable is not None and dkey is not None:
                unreadable(dkey, exc.strerror or type(exc).__name__)

        for dirpath, dirnames, filenames in os.walk(top, onerror=refused, followlinks=False):
            dkey = self.dir_key(dirpath)
            if dkey is None:
                dirnames[:] = []
                continue
            dirnames[:] = [d for d in dirnames if not any(fnmatchcase(d, p) for p in self.ignore)]
            for name in filenames:
                key = self.key_of(os.path.join(dirpath, name))
                if key is not None:
                    yield key
