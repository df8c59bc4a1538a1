"""Settings: the packaged defaults, a user's TOML file, then command-line flags.

Resolution order for every setting: flag, then environment (``GRIPWATCH_CONFIG`` names a
config file), then the config file, then the packaged ``default.toml``.
"""

from __future__ import annotations

import math
import os
import tomllib
from collections.abc import Callable
from dataclasses import dataclass, field, fields, replace
from importlib import resources
from pathlib import Path
from typing import Any

from gripwatch.config_file import read_toml_file
from gripwatch.errors import ConfigError, InvalidParameterError, OpeningsClashError
from planner.params import PlanParams
from planner.units import PLURAL_OF

__all__ = [
    "Config",
    "PartSettings",
    "PART_UNITS",
    "RerunSettings",
    "ArchiveSettings",
    "ARCHIVE_COMPRESSIONS",
    "WatchSettings",
    "CheckSettings",
    "ComputeSettings",
    "load_config",
    "default_toml_text",
    "shown_number",
    "exceeds_max_opening",
]

_DEFAULT_NAME = "<packaged default.toml>"


_UP_AXES = ("x", "y", "z")  # the keys of gripwatch.parts.frames.PLANE_AXES

# Length units gripwatch/parts can convert a file's declared units to (trimesh's table,
# without its symbols and astronomical units), named as the planner's torque table names
# them; a test keeps each convertible. Not asked of trimesh, so that loading a config does
# not import trimesh.
_UNIT_ABBREVIATIONS = ("mm", "cm", "m", "in")
_UNIT_PLURALS = PLURAL_OF  # the planner's torque knows each of them
PART_UNITS: frozenset[str] = frozenset(
    [*_UNIT_ABBREVIATIONS, *_UNIT_PLURALS, *_UNIT_PLURALS.values()]
)
_UNITS_KNOWN = (
    f"use {', '.join(_UNIT_ABBREVIATIONS)} or {', '.join(_UNIT_PLURALS)} (plurals too)"
)


def _finite_at_least_zero(name: str, value: float) -> None:
    if not value >= 0:
        raise InvalidParameterError(name, value, "must be >= 0")
    if math.isinf(value):
        raise InvalidParameterError(name, value, "must be a finite number")


def _finite_above_zero(name: str, value: float) -> None:
    if not value > 0:
        raise InvalidParameterError(name, value, "must be > 0")
    if math.isinf(value):
        raise InvalidParameterError(name, value, "must be a finite number")


@dataclass(frozen=True, slots=True)
class PartSettings:
    up_axis: str = "z"
    units: str = "mm"  # trimesh ignores case and blanks, so "MM" and " mm" stay accepted
    density: float = 0.0
    simplify_tolerance: float = 0.005
    max_file_mb: float = 200.0
    com_override: dict[str, tuple[float, float, float]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.up_axis not in _UP_AXES:
            raise InvalidParameterError("up_axis", self.up_axis, 'must be "x", "y" or "z"')
        if self.units.strip().lower() not in PART_UNITS:
            problem = f"unknown unit {self.units!r}; {_UNITS_KNOWN}"
            raise InvalidParameterError("units", self.units, problem)
        _finite_at_least_zero("density", self.density)
        _finite_at_least_zero("simplify_tolerance", self.simplify_tolerance)
        # inf would overflow the watcher's byte limit
        _finite_above_zero("max_file_mb", self.max_file_mb)


@dataclass(frozen=True, slots=True)
class RerunSettings:
    top_n: int = 5  # 0: no grip drawn (all are still in the data)
    rrd: str = ""
    spawn: bool = False
    serve: str = ""
    connect: str = ""

    def __post_init__(self) -> None:
        if self.top_n < 0:
            raise InvalidParameterError("top_n", self.top_n, "must be >= 0")


# the keys of gripwatch.archive.writer.COMPRESSIONS (a test keeps them equal); named here
# so that loading a config does not import the MCAP and protobuf libraries
ARCHIVE_COMPRESSIONS = ("zstd", "lz4", "none")


@dataclass(frozen=True, slots=True)
class ArchiveSettings:
    """Checked as the archive writer checks its options, so that a bad value is named
    with its setting when the config loads, not with an output file when one opens."""

    recordings: str = "recordings"
    rotate_mb: float = 256.0
    chunk_kb: int = 64
    compression: str = "zstd"

    def __post_init__(self) -> None:
        _finite_above_zero("rotate_mb", self.rotate_mb)  # inf overflows the writer's byte limit
        if self.chunk_kb < 1:
            raise InvalidParameterError("chunk_kb", self.chunk_kb, "must be >= 1")
        if self.compression not in ARCHIVE_COMPRESSIONS:
            wanted = ", ".join(f'"{c}"' for c in ARCHIVE_COMPRESSIONS[:-1])
            raise InvalidParameterError(
                "compression",
                self.compression,
                f'must be {wanted} or "{ARCHIVE_COMPRESSIONS[-1]}"',
            )


MAX_WAIT_S = 86400.0
_WAITS_S = (
    "poll_interval_s",
    "debounce_s",
    "stable_s",
    "unclosed_stable_s",
    "polling_stable_s",
    "part_timeout_s",
    "shutdown_grace_s",
)
_NO_LIMIT_S = ("part_timeout_s", "shutdown_grace_s")


@dataclass(frozen=True, slots=True)
class WatchSettings:
    extensions: tuple[str, ...] = ()
    ignore: tuple[str, ...] = ()
    polling: bool = False
    poll_interval_s: float = 1.0
    debounce_s: float = 0.2
    stable_s: float = 0.3
    read_retries: int = 3
    workers: int = 2
    part_timeout_s: float = 60.0
    scan_at_start: bool = True
    unclosed_stable_s: float = 3.0
    polling_stable_s: float = 2.0
    shutdown_grace_s: float = 5.0

    def __post_init__(self) -> None:
        # inf is refused where it breaks: the polling observer's sleep overflows, and a
        # part whose wait before a look never ends is never planned. A part_timeout_s or
        # shutdown_grace_s of inf means no limit. Any other time is at most a day: 1e300
        # broke the same waits as inf did (a thread's wait has a limit of ~9e9 s).
        _finite_above_zero("poll_interval_s", self.poll_interval_s)
        for name in ("debounce_s", "stable_s", "unclosed_stable_s", "polling_stable_s"):
            _finite_at_least_zero(name, getattr(self, name))
        if not self.part_timeout_s > 0:
            raise InvalidParameterError("part_timeout_s", self.part_timeout_s, "must be > 0")
        for name in ("shutdown_grace_s", "read_retries"):
            if not getattr(self, name) >= 0:
                raise InvalidParameterError(name, getattr(self, name), "must be >= 0")
        for name in _WAITS_S:
            value = getattr(self, name)
            if MAX_WAIT_S < value < math.inf:
                raise InvalidParameterError(
                    name, value, f"must be at most {MAX_WAIT_S:g} s (a day)"
                    + (", or inf for no limit" if name in _NO_LIMIT_S else "")
                )
        if self.workers < 1:
            raise InvalidParameterError("workers", self.workers, "must be at least 1")
        for ext in self.extensions:
            if not ext.startswith("."):
                raise InvalidParameterError("extensions", ext, 'each must start with "."')


@dataclass(frozen=True, slots=True)
class CheckSettings:
    max_mu_required: float = 1.0
    max_delta: float = math.inf
    min_grips: int = 1

    def __post_init__(self) -> None:
        for name in ("max_mu_required", "max_delta"):
            value = getattr(self, name)
            if math.isnan(value):  # a flag's "nan" (the file refuses NaN itself)
                raise InvalidParameterError(name, value, "must be a number (not NaN)")
            if not value >= 0:
                raise InvalidParameterError(name, value, "must be >= 0")
        if self.min_grips < 1:
            raise InvalidParameterError("min_grips", self.min_grips, "must be at least 1")


@dataclass(frozen=True, slots=True)
class ComputeSettings:
    threads: int = 0  # 0: the planner's default (one per usable CPU core, at most 2)

    def __post_init__(self) -> None:
        if self.threads < 0:
            raise InvalidParameterError("threads", self.threads, "must be >= 0 (0: automatic)")

    @property
    def plan_threads(self) -> int | None:
        """The planner's ``threads`` argument: None where the count is automatic."""
        return self.threads or None


@dataclass(frozen=True, slots=True)
class Config:
    """Every setting, resolved. ``source`` names the user file (or the default)."""

    planner: PlanParams
    part: PartSettings
    rerun: RerunSettings
    archive: ArchiveSettings
    watch: WatchSettings
    check: CheckSettings
    compute: ComputeSettings
    source: str = _DEFAULT_NAME
    planner_in_file: frozenset[str] = frozenset()  # the [planner] keys ``source`` set

    def planner_origin(self, key: str) -> str:
        """Where the planner's ``key`` was set: the user's file or the packaged defaults
        (flags are the command's to name)."""
        return self.source if key in self.planner_in_file else _DEFAULT_NAME

    def with_planner(self, **changes: Any) -> Config:
        """A copy with planner parameters changed (flags); validated like the file."""
        changes = {k: v for k, v in changes.items() if v is not None}
        if not changes:
            return self
        known = {f.name for f in fields(PlanParams)}
        for name in changes:
            if name not in known:
                raise ConfigError(
                    "arguments", name, f"unknown planner parameter; known: {sorted(known)}"
                )
        try:
            return replace(self, planner=replace(self.planner, **changes))
        except OpeningsClashError as exc:
            raise self.openings_clash(changes) from exc
        except InvalidParameterError as exc:
            raise ConfigError("arguments", exc.name, f"{exc.value!r}: {exc.requirement}") from exc

    def openings_clash(
        self,
        given: dict[str, Any],
        *,
        source: str = "arguments",
        name: Callable[[str], str] = str,
        origin: Callable[[str], str] = lambda _key: "arguments",
        shown: Callable[[Any], str] | None = None,
    ) -> ConfigError:
        """The error for a min_opening above max_opening where ``given`` (arguments or
        flags) set one or both: it names where each came from, since the one to change
        may be in the config file. ``source``, ``name`` and ``origin`` say how the caller
        names what it was given (``command line``, ``--min-opening``); ``shown`` shows a
        given value (as typed; by default as a setting's number)."""
        shown = shown or shown_number
        if "max_opening" in given:
            high, high_from = shown(given["max_opening"]), origin("max_opening")
        else:
            high = shown_number(self.planner.max_opening)
            high_from = self.planner_origin("max_opening")
        problem = exceeds_max_opening(high, high_from)
        if "min_opening" in given:
            low = shown(given["min_opening"])
            return ConfigError(source, name("min_opening"), f"{low}: {problem}")
        low = shown_number(self.planner.min_opening)
        where = self.planner_origin("min_opening")
        return ConfigError(where, "planner.min_opening", f"{low}: {problem}")

    def to_json(self) -> dict[str, Any]:
        """All settings as JSON-ready data (for the archive's session record)."""
        out: dict[str, Any] = {"source": self.source}
        for name in ("planner", "part", "rerun", "archive", "watch", "check", "compute"):
            section = getattr(self, name)
            values = (
                section.to_json()
                if name == "planner"
                else {f.name: getattr(section, f.name) for f in fields(section)}
            )
            out[name] = {k: (list(v) if isinstance(v, tuple) else v) for k, v in values.items()}
            for k, v in out[name].items():
                if isinstance(v, float) and not math.isfinite(v):
                    out[name][k] = str(v)
        return out


def default_toml_text() -> str:
    """The packaged defaults, as text (equal to ``configs/default.toml``)."""
    return resources.files("gripwatch").joinpath("default.toml").read_text(encoding="utf-8")


_SECTIONS: dict[str, type] = {
    "planner": PlanParams,
    "part": PartSettings,
    "rerun": RerunSettings,
    "archive": ArchiveSettings,
    "watch": WatchSettings,
    "check": CheckSettings,
    "compute": ComputeSettings,
}


def shown_number(value: float) -> str:
    """A setting's number as a person reads it: ``20`` for 20.0, else its repr."""
    return repr(float(value)).removesuffix(".0")


def exceeds_max_opening(max_opening: str, origin: str) -> str:
    """The problem of a min_opening above ``max_opening``, which may have been set
    elsewhere than min_opening: it names where, so the user knows which one to change."""
    return f"must not exceed max_opening = {max_opening} (from {origin})"


def _coerce(file: str, key: str, default: Any, value: Any) -> Any:
    """Check one value against the type of its default; say what arrived if it is wrong."""
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ConfigError(file, key, f"expected true or false, got {value!r}")
        return value
    if isinstance(default, int) and not isinstance(default, bool):
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(file, key, f"expected a whole number, got {value!r}")
        return value
    if isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(file, key, f"expected a number, got {value!r}")
        if math.isnan(float(value)):
            raise ConfigError(file, key, "NaN is not allowed")
        return float(value)
    if isinstance(default, str):
        if not isinstance(value, str):
            raise ConfigError(file, key, f"expected a string, got {value!r}")
        return value
    if isinstance(default, tuple | list):
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise ConfigError(file, key, f"expected a list of strings, got {value!r}")
        return tuple(value)
    return value


def _com_overrides(file: str, table: Any) -> dict[str, tuple[float, float, float]]:
    if not isinstance(table, dict):
        raise ConfigError(file, "part.com_override", "expected a table of name = [x, y, z]")
    out: dict[str, tuple[float, float, float]] = {}
    for name, xyz in table.items():
        key = f"part.com_override.{name}"
        ok = (
            isinstance(xyz, list)
            and len(xyz) == 3
            and all(
                isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
                for v in xyz
            )
        )
        if not ok:
            raise ConfigError(file, key, f"expected [x, y, z] of finite numbers, got {xyz!r}")
        out[name] = (float(xyz[0]), float(xyz[1]), float(xyz[2]))
    return out


def _build_section(file: str, name: str, defaults: dict[str, Any], user: dict[str, Any]) -> Any:
    cls = _SECTIONS[name]
    known = {f.name for f in fields(cls)}
    values: dict[str, Any] = {}
    for key, value in {**defaults, **user}.items():
        where = file if key in user else _DEFAULT_NAME
        if key not in known:
            raise ConfigError(where, f"{name}.{key}", "unknown setting")
        if name == "part" and key == "com_override":
            values[key] = _com_overrides(where, value)
            continue
        values[key] = _coerce(where, f"{name}.{key}", defaults.get(key, value), value)
    try:
        return cls(**values)
    except OpeningsClashError as exc:
        origin = file if "max_opening" in user else _DEFAULT_NAME
        problem = exceeds_max_opening(shown_number(exc.max_opening), origin)
        value = shown_number(values["min_opening"])
        raise ConfigError(file, "planner.min_opening", f"{value}: {problem}") from exc
    except InvalidParameterError as exc:
        raise ConfigError(file, f"{name}.{exc.name}", exc.requirement) from exc


def _unknown_section(name: str, defaults: dict[str, Any]) -> str:
    """"unknown section", and where a key of that name belongs when it is one (``mu`` at the
    top of the file, where it is no section: ``[planner]``)."""
    homes = [section for section in _SECTIONS if name in defaults.get(section, {})]
    if not homes:
        return "unknown section"
    where = " or ".join(f"[{h}]" for h in homes)
    return f"unknown section; a key {name!r} belongs under {where}"


def load_config(path: str | Path | None = None) -> Config:
    """Resolve settings from the packaged defaults and an optional user file.

    Parameters
    ----------
    path : a TOML file; when None, ``$GRIPWATCH_CONFIG`` if set, else defaults only.

    Raises
    ------
    ConfigError
        naming the file, the key and the problem.
    """
    shown = None if path is None else str(path)  # how errors name the file
    if path is None and os.environ.get("GRIPWATCH_CONFIG"):
        path = os.environ["GRIPWATCH_CONFIG"]
        shown = f"{path} (from $GRIPWATCH_CONFIG)"
    defaults = tomllib.loads(default_toml_text())
    user: dict[str, Any] = {}
    file = _DEFAULT_NAME
    if path is not None and shown is not None:
        file = shown
        user = read_toml_file(Path(path), shown)
        for section in user:
            if section not in _SECTIONS:
                raise ConfigError(file, section, _unknown_section(section, defaults))
            if not isinstance(user[section], dict):
                raise ConfigError(file, section, "expected a table")
    built = {
        name: _build_section(file, name, defaults.get(name, {}), user.get(name, {}))
        for name in _SECTIONS
    }
    in_file = frozenset(user.get("planner", {}))
    return Config(**built, source=file, planner_in_file=in_file)
