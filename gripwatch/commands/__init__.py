"""Subcommands of the gripwatch CLI, one module each."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_config_argument(parser: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
    """``--config FILE``, taken by every command that reads settings."""
    parser.add_argument(
        "--config",
        type=Path,
        metavar="FILE",
        default=None,
        help="a TOML config (default: $GRIPWATCH_CONFIG, else the built-in defaults)",
    )
