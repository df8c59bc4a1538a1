"""Benchmarks behind ``gripwatch bench``: one module per section, each ``run(quick=...)``."""
