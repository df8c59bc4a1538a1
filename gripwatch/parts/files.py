"""Part files on disk: which format an extension means, reading within the size limit,
and the quick checks that tell a damaged or mislabelled file from a real one.

trimesh reads garbage, empty and truncated STL and OBJ files as meshes with no faces, and
fails on other damaged files with errors that name its internals. The checks here look at
the few bytes each format must start with (and, for binary STL, the size its header
implies) so that such files are refused with a message that names the problem.
"""

from __future__ import annotations

import struct
from pathlib import Path

from gripwatch.errors import PartError

__all__ = [
    "FORMATS",
    "EXTENSIONS",
    "format_of",
    "read_part_file",
    "check_signature",
    "too_big",
]

# extension -> format name (the trimesh file type)
EXTENSIONS: dict[str, str] = {
    ".stl": "stl",
    ".obj": "obj",
    ".ply": "ply",
    ".off": "off",
    ".glb": "glb",
    ".gltf": "gltf",
    ".3mf": "3mf",
    ".step": "step",
    ".stp": "step",
}
FORMATS: tuple[str, ...] = ("stl", "obj", "ply", "off", "glb", "gltf", "3mf", "step")

_MB = 1_000_000  # bytes; max_file_mb counts decimal megabytes
_STL_HEADER = 84
_STL_TRIANGLE = 50


def format_of(path: str | Path) -> str:
    """The format name of a part file, from its extension (case-insensitive).

    Raises
    ------
    PartError (stage "read")
        For an extension gripwatch does not read.
    """
    suffix = Path(path).suffix.lower()
    if suffix not in EXTENSIONS:
        known = ", ".join(EXTENSIONS)
        shown = f"'{suffix}'" if suffix else "no extension"
        raise PartError(path, f"unknown file type {shown}: expected one of {known}", stage="read")
    return EXTENSIONS[suffix]


def read_part_file(path: str | Path, *, max_file_mb: float, data: bytes | None = None) -> bytes:
    """The bytes of a part file, refusing files over ``max_file_mb`` before reading them.

    Parameters
    ----------
    path : the part file
    max_file_mb : size limit in decimal megabytes (10^6 bytes)
    data : the content, when the caller has read it already (then nothing is read)

    Returns
    -------
    bytes, never empty

    Raises
    ------
    PartError (stage "read")
        Missing file, a directory or other non-regular file, unreadable, over the limit,
        or empty.
    """
    limit = max_file_mb * _MB
    if data is None:
        p = Path(path)
        try:
            size = p.stat().st_size
            if p.is_dir():
                raise PartError(path, "is a directory, not a part file", stage="read")
            if not p.is_file():  # a pipe or a device: reading it could wait forever
                raise PartError(path, "not a regular file", stage="read")
            if size > limit:
                raise PartError(path, too_big(size, max_file_mb), stage="read")
            data = p.read_bytes()
        except FileNotFoundError as exc:
            raise PartError(path, "file not found", stage="read") from exc
        except PermissionError as exc:
            raise PartError(path, "cannot read: permission denied", stage="read") from exc
        except OSError as exc:
            raise PartError(path, f"cannot read: {exc.strerror or exc}", stage="read") from exc
    if len(data) > limit:
        raise PartError(path, too_big(len(data), max_file_mb), stage="read")
    if len(data) == 0:
        raise PartError(path, "file is empty (0 bytes)", stage="read")
    return data


def too_big(size: int, max_file_mb: float) -> str:
    """The problem of a file over ``part.max_file_mb``, for ``plan`` and the watcher alike."""
    # enough digits that the size shows as over the limit, however small the limit is
    return f"file is {size / _MB:.4g} MB, over the {max_file_mb:g} MB limit (part.max_file_mb)"


def _is_ascii_stl(data: bytes) -> bool:
    head = data[:1024].lstrip()
    return head[:5].lower() == b"solid" and (b"facet" in data[:4096] or b"endsolid" in data)


def check_signature(path: str | Path, data: bytes, fmt: str) -> str:
    """Check that ``data`` starts the way files of ``fmt`` must; name the STL flavour.

    Parameters
    ----------
    path : the file (for messages)
    data : its content, not empty
    fmt : a name from :data:`FORMATS`

    Returns
    -------
    ``fmt``, except for STL: "stl-binary" or "stl-ascii"

    Raises
    ------
    PartError (stage "load")
        When the content cannot be a file of that format, e.g. a truncated binary STL.
    """
    head = data[:64].lstrip(b"\xef\xbb\xbf \t\r\n")
    problem = ""
    if fmt == "stl":
        return _check_stl(path, data)
    if fmt == "ply" and not head.startswith(b"ply"):
        problem = "not a PLY file: it does not start with 'ply'"
    elif fmt == "off" and b"OFF" not in data[:256].upper():
        problem = "not an OFF file: no 'OFF' header"
    elif fmt == "glb" and not data.startswith(b"glTF"):
        problem = "not a GLB file: it does not start with the 'glTF' magic bytes"
    elif fmt == "gltf" and not head.startswith(b"{"):
        problem = "not a glTF file: it is not JSON text"
    elif fmt == "3mf" and not data.startswith(b"PK\x03\x04"):
        problem = "not a 3MF file: it is not a zip archive"
    elif fmt == "step" and not head.upper().startswith(b"ISO-10303-21"):
        problem = "not a STEP file: it does not start with 'ISO-10303-21'"
    if problem:
        raise PartError(path, problem, stage="load")
    return fmt


def _check_stl(path: str | Path, data: bytes) -> str:
    if len(data) >= _STL_HEADER:
        (count,) = struct.unpack_from("<I", data, 80)
        expected = _STL_HEADER + _STL_TRIANGLE * count
        # the size test comes first: binary headers may also begin with "solid"
        if expected == len(data):
            return "stl-binary"
    if _is_ascii_stl(data):
        return "stl-ascii"
    if len(data) < _STL_HEADER:
        raise PartError(
            path,
            f"not an STL file: {len(data)} bytes is shorter than a binary STL header "
            "and it is not ASCII STL ('solid ... facet ...')",
            stage="load",
        )
    if expected > len(data):
        problem = (
            f"binary STL is truncated or not an STL: its header declares {count} triangles "
            f"({expected} bytes) but the file has {len(data)} bytes"
        )
    else:
        problem = (
            f"binary STL is damaged or not an STL: {len(data) - expected} bytes follow the "
            f"{count} triangles its header declares"
        )
    raise PartError(path, problem, stage="load")
