"""Validation of the decomposition parameters; a bad value is an InputError naming it."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError


def _integer(name: str, value: object, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise InputError(name, f"must be an integer >= {low}, got {value!r}")
    return int(value)


def check_k(k: object) -> int:
    """Features per landmark, k >= 1."""
    return _integer("k", k, 1)


def check_eps(eps: object) -> int:
    """Overlap radius in graph hops, eps >= 0."""
    return _integer("eps", eps, 0)


def check_delta(delta: object) -> int:
    """Hole threshold in poses, delta >= 0."""
    return _integer("delta", delta, 0)


def check_phi(phi: object) -> float:
    """Algorithm C's fraction of unassigned poses in a ball, 0 < phi <= 1."""
    if isinstance(phi, bool) or not isinstance(phi, (int, float, np.floating)) or not 0 < phi <= 1:
        raise InputError("phi", f"must be a number in (0, 1], got {phi!r}")
    return float(phi)


@dataclass(frozen=True)
class SolverParams:
    """The algorithm-specific parameters a registered solver may read (``driver.ALGORITHMS``)."""

    phi: float = 0.85  # Algorithm C's fraction of unassigned poses in a ball (check_phi)


def as_rng(rng: np.random.Generator | int | None) -> np.random.Generator:
    """A Generator from a Generator, an integer seed, or None (seed 0: runs stay reproducible)."""
    if isinstance(rng, np.random.Generator):
        return rng
    if rng is None:
        return np.random.default_rng(0)
    if isinstance(rng, (int, np.integer)) and not isinstance(rng, bool) and rng >= 0:
        return np.random.default_rng(int(rng))
    raise InputError("rng", f"must be a numpy Generator or a seed >= 0, got {rng!r}")
