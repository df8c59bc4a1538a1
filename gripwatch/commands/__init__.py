"""Subcommands of the gripwatch CLI, one module each."""
