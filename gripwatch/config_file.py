"""One user config file, read as TOML: its bytes, their UTF-8 text, the table in it.

Every way the reading can fail is one :class:`ConfigError` line naming the file as the
user gave it and the problem, so that a designer sees what to fix, not a traceback.
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from gripwatch.errors import ConfigError

__all__ = ["read_toml_file"]

_UTF16_MARKS = (b"\xff\xfe", b"\xfe\xff")  # byte-order marks, little- and big-endian
_UTF32_MARKS = (b"\xff\xfe\x00\x00", b"\x00\x00\xfe\xff")


def _not_utf8(data: bytes, exc: UnicodeDecodeError) -> str:
    """What is wrong with a config that is not UTF-8 (TOML allows nothing else)."""
    if data.startswith(_UTF32_MARKS):  # before UTF-16: its little-endian mark starts alike
        return "not UTF-8 text: it is UTF-32; save it as UTF-8"
    if data.startswith(_UTF16_MARKS):
        # Windows editors save UTF-16 unless told otherwise
        return "not UTF-8 text: it is UTF-16; save it as UTF-8"
    bad = data[exc.start]
    return f"not UTF-8 text: byte 0x{bad:02x} at offset {exc.start}; save it as UTF-8"


def read_toml_file(path: Path, shown: str) -> dict[str, Any]:
    """The TOML table in ``path``; ``shown`` is how an error names the file.

    Raises
    ------
    ConfigError
        when the file is missing or unreadable, not UTF-8, or not valid TOML.
    """
    try:
        data = path.read_bytes()
    except FileNotFoundError as exc:
        raise ConfigError(shown, "", "file not found") from exc
    except OSError as exc:
        raise ConfigError(shown, "", f"cannot read: {exc.strerror}") from exc
    try:
        # -sig: a leading byte-order mark, which Windows Notepad writes, is dropped; TOML
        # itself has no place for it and stopped at "line 1, column 1"
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ConfigError(shown, "", _not_utf8(data, exc)) from exc
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(shown, "", f"not valid TOML: {exc}") from exc
