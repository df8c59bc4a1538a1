"""Every pair entry of a plan, kept as columns and made into ``PairResult``s when asked.

A finely tessellated slice has millions of feature pairs that pass the friction test, and
most of them carry nothing but a reason. One Python object per pair would cost far more
memory than the plan itself, so the table keeps per pair its two feature indices and its
angles, per (pair, mode) a reason code, and the grips and cones of the few pairs that
have them; ``table[i]`` builds entry ``i`` on the spot.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from typing import Any, overload

import numpy as np
import numpy.typing as npt

from planner.geometry import FloatArray
from planner.result import ConeResult, Grip, PairResult

__all__ = ["REASONS", "PairTable"]

# a pair's reason code indexes this tuple; -1 is no reason (the pair has grips)
REASONS = ("epsilon", "friction", "opening", "accessibility")


class PairTable(Sequence[PairResult]):
    """Entries mode by mode (``modes``), each mode's in pair order: entry ``i`` is pair
    ``i % n_pairs`` in mode ``modes[i // n_pairs]``."""

    def __init__(
        self,
        names: Sequence[str],
        feature_a: npt.NDArray[np.int32],
        feature_b: npt.NDArray[np.int32],
        beta_rad: FloatArray,
        gamma_rad: FloatArray,
        modes: tuple[str, ...],
        reason: npt.NDArray[np.int8],
        grips: dict[int, tuple[Grip, ...]],
        cones: dict[int, tuple[ConeResult, ...]],
    ) -> None:
        if len(reason) != len(feature_a) * len(modes):
            raise ValueError("one reason code per pair and mode is needed")
        self._names = names
        self._a, self._b = feature_a, feature_b
        self._beta, self._gamma = beta_rad, gamma_rad
        self._modes = modes
        self._reason = reason
        self._grips, self._cones = grips, cones

    def __len__(self) -> int:
        return len(self._reason)

    @overload
    def __getitem__(self, i: int) -> PairResult: ...

    @overload
    def __getitem__(self, i: slice) -> tuple[PairResult, ...]: ...

    def __getitem__(self, i: int | slice) -> PairResult | tuple[PairResult, ...]:
        if isinstance(i, slice):
            return tuple(self._entry(j) for j in range(*i.indices(len(self))))
        n = len(self)
        if not -n <= i < n:
            raise IndexError(f"pair entry {i} of {n}")
        return self._entry(i % n)

    def __iter__(self) -> Iterator[PairResult]:
        return (self._entry(i) for i in range(len(self)))

    def __eq__(self, other: object) -> bool:
        if isinstance(other, PairTable | tuple | list):
            return len(self) == len(other) and all(x == y for x, y in zip(self, other, strict=True))
        return NotImplemented

    __hash__ = None  # type: ignore[assignment]

    def entries_json(self) -> list[dict[str, Any]]:
        """``[entry.to_json() for entry in self]``, equal to it value for value, without
        building the entries: a fine tessellation has some 10^5 of them, nearly all
        carrying nothing but a reason."""
        names = self._names
        a_names = [names[k] for k in self._a.tolist()]
        b_names = [names[k] for k in self._b.tolist()]
        beta_deg = [math.degrees(x) for x in self._beta.tolist()]
        gamma_deg = [math.degrees(x) for x in self._gamma.tolist()]
        reasons = [None if code < 0 else REASONS[code] for code in self._reason.tolist()]
        n_pairs = len(self._a)
        with_grips, with_cones = self._grips, self._cones
        out: list[dict[str, Any]] = []
        for m, mode in enumerate(self._modes):
            for k in range(n_pairs):
                i = m * n_pairs + k
                grips, cones = with_grips.get(i), with_cones.get(i)
                out.append(
                    {
                        "features": [a_names[k], b_names[k]],
                        "mode": mode,
                        "beta_deg": beta_deg[k],
                        "gamma_deg": gamma_deg[k],
                        "grips": [g.to_json() for g in grips] if grips else [],
                        "reason": reasons[i],
                        "cones": [c.to_json() for c in cones] if cones else [],
                    }
                )
        return out

    def _entry(self, i: int) -> PairResult:
        k = i % len(self._a)
        code = int(self._reason[i])
        return PairResult(
            (self._names[int(self._a[k])], self._names[int(self._b[k])]),
            self._modes[i // len(self._a)],
            float(self._beta[k]),
            float(self._gamma[k]),
            self._grips.get(i, ()),
            None if code < 0 else REASONS[code],
            self._cones.get(i, ()),
        )
