"""Benchmarks behind ``gripwatch bench``: one module per section, each with ``run(*, quick)``.

Every ``run`` returns rows ``{"section", "case", "metric", "value", "target"}``.
"""

from __future__ import annotations

__all__: list[str] = []
