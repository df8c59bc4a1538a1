"""Which sinks a rerun recording gets: the flags, the ``[rerun]`` settings, a default.

Each sink is resolved flag, then the ``[rerun]`` config section, then the caller's default
(the watcher passes a file under ``recordings/``), and checked before anything is planned
or logged: a value that cannot mean anything (a port of ``99999``, an unwritable folder)
is a :class:`SinkError` naming the flag or the setting.

Network servers bind to 127.0.0.1 unless a host is given: a design under review should not
be visible to the whole network by accident.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import urlsplit

from gripwatch.config import RerunSettings
from gripwatch.errors import SinkError
from gripwatch.rrd_target import check_rrd_target

__all__ = ["SinkOptions", "add_sink_arguments", "connect_url", "parse_serve"]

_DEFAULT_HOST = "127.0.0.1"


def add_sink_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--rrd FILE``, ``--spawn``, ``--serve [HOST:]PORT`` and ``--connect URL``."""
    group = parser.add_argument_group("rerun viewer")
    group.add_argument(
        "--rrd",
        metavar="FILE",
        default=None,
        help="save the rerun recording to FILE (open it later with `rerun FILE`)",
    )
    group.add_argument(
        "--spawn",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="start a native rerun viewer (needs a display)",
    )
    group.add_argument(
        "--serve",
        metavar="[HOST:]PORT",
        default=None,
        help="host a web viewer at http://HOST:PORT (HOST defaults to 127.0.0.1)",
    )
    group.add_argument(
        "--connect",
        metavar="URL",
        default=None,
        help="stream to a running viewer, e.g. rerun+http://127.0.0.1:9876/proxy or just a port",
    )


def parse_serve(text: str, *, option: str = "--serve") -> tuple[str, int]:
    """``"9090"`` -> ``("127.0.0.1", 9090)``; ``"0.0.0.0:9090"``; ``"[::1]:9090"``.

    Raises
    ------
    SinkError
        when the text is not ``[HOST:]PORT`` with a port in 1..65535.
    """
    raw = text.strip()
    host, sep, port_text = raw.rpartition(":")
    if not sep:
        host, port_text = _DEFAULT_HOST, raw
    host = host.strip("[]") or _DEFAULT_HOST
    if not port_text.isdigit() or not 1 <= int(port_text) <= 65535:
        raise SinkError(option, text, "expected [HOST:]PORT with a port in 1..65535")
    return host, int(port_text)


def connect_url(text: str, *, option: str = "--connect") -> str:
    """A viewer URL from a URL, ``HOST:PORT`` or a port (as the rerun CLI accepts them).

    Raises
    ------
    SinkError
        when the URL's scheme is not rerun://, rerun+http:// or rerun+https://.
    """
    raw = text.strip()
    if "://" not in raw:
        host, port = parse_serve(raw, option=option)
        return f"rerun+http://{_url_host(host)}:{port}/proxy"
    parts = urlsplit(raw)
    if parts.scheme not in ("rerun", "rerun+http", "rerun+https") or not parts.hostname:
        raise SinkError(option, text, "expected rerun+http://HOST:PORT/proxy (or a port)")
    return raw


def _url_host(host: str) -> str:
    return f"[{host}]" if ":" in host else host


@dataclass(frozen=True, slots=True)
class SinkOptions:
    """The sinks of one recording; empty strings and False mean "not this one"."""

    rrd: str = ""
    spawn: bool = False
    serve: str = ""
    connect: str = ""
    # how errors name the .rrd file's source: the flag, or the setting and its config file
    rrd_named: str = field(default="--rrd", compare=False)

    @classmethod
    def resolve(
        cls,
        args: argparse.Namespace | None,
        settings: RerunSettings,
        *,
        default_rrd: Path | None = None,
        source: str = "",
    ) -> SinkOptions:
        """Each sink from its flag, else the ``[rerun]`` config, else ``default_rrd`` (file only).

        Raises
        ------
        SinkError
            when ``serve`` or ``connect`` cannot be parsed, or the ``.rrd`` file cannot be
            written (checked here, before any planning or logging).
        """

        def flag(name: str) -> object:
            return getattr(args, name, None) if args is not None else None

        rrd = flag("rrd")
        spawn = flag("spawn")
        serve = flag("serve")
        connect = flag("connect")

        def named(flag_value: object, name: str) -> str:
            """The flag, or the setting and the config file it came from."""
            if flag_value is not None:
                return f"--{name}"
            return f"{source}: rerun.{name}" if source else f"rerun.{name}"

        options = cls(
            rrd=str(rrd)
            if rrd is not None
            else (settings.rrd or (str(default_rrd) if default_rrd else "")),
            spawn=bool(spawn) if spawn is not None else settings.spawn,
            serve=str(serve) if serve is not None else settings.serve,
            connect=str(connect) if connect is not None else settings.connect,
            rrd_named=named(rrd, "rrd")
            if rrd is not None or settings.rrd
            else ("recording" if default_rrd else "--rrd"),  # a default: no flag to name
        )
        if options.rrd:
            check_rrd_target(options.rrd, option=options.rrd_named)
        if options.serve:
            parse_serve(options.serve, option=named(serve, "serve"))
        if options.connect:
            connect_url(options.connect, option=named(connect, "connect"))
        return options

    @property
    def any(self) -> bool:
        """Whether any sink is asked for (without one, a Recording logs into the void)."""
        return bool(self.rrd or self.spawn or self.serve or self.connect)
