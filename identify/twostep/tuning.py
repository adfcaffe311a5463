"""Noise-covariance tuning by coordinate search on held-out experiments."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Protocol, TypeVar


class Scalable(Protocol):
    def scaled(self, **factors: float) -> Scalable: ...


N = TypeVar("N", bound=Scalable)


def coordinate_search(start: N, names: Sequence[str], cost: Callable[[N], float], step: float = 10.0,
                      passes: int = 2, tolerance: float = 1e-3) -> tuple[N, float]:
    """Scale one intensity at a time by ``step`` (then its square root on the next pass) up or down
    while ``cost`` falls by more than ``tolerance`` (relative); returns the best and its cost."""
    best, best_cost = start, cost(start)
    for _ in range(passes):
        for name in names:
            for f in (step, 1.0 / step):
                while True:
                    cand = best.scaled(**{name: f})
                    c = cost(cand)
                    if c < best_cost * (1 - tolerance):
                        best, best_cost = cand, c
                    else:
                        break
        step = step ** 0.5
    return best, best_cost
