"""Mixture distributions for the random world generator (thesis Table 8.1, SPEC §5.2).

Every generator parameter is a finite mixture of uniform and normal components, written in the
config as a list such as ``[{p: 0.5, uniform: [5, 9]}, {p: 0.5, normal: [8, 2]}]``; ``normal`` is
[mean, standard deviation]. Counts (sides, obstacles) round the sample to the nearest integer; a
uniform component of a count is discrete uniform on {low, ..., high}, so U(4, 4) is exactly 4.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InputError


@dataclass(frozen=True)
class Component:
    """One mixture component: ``kind`` 'uniform' (a = low, b = high) or 'normal' (a = mean, b = sd)."""

    weight: float
    kind: str
    a: float
    b: float


@dataclass(frozen=True)
class Mixture:
    """A finite mixture of uniform and normal components whose weights sum to 1."""

    components: tuple[Component, ...]

    def _pick(self, rng: np.random.Generator, size: int) -> np.ndarray:
        weights = np.array([c.weight for c in self.components])
        return rng.choice(len(weights), size=size, p=weights / weights.sum())

    def sample(self, rng: np.random.Generator, size: int, minimum: float = -np.inf) -> np.ndarray:
        """``size`` real samples, clipped below at ``minimum``."""
        which = self._pick(rng, size)
        out = np.empty(size)
        for idx, c in enumerate(self.components):
            sel = which == idx
            n = int(sel.sum())
            out[sel] = rng.uniform(c.a, c.b, n) if c.kind == "uniform" else rng.normal(c.a, c.b, n)
        return np.maximum(out, minimum)

    def sample_count(self, rng: np.random.Generator, minimum: int) -> int:
        """One integer sample (normal components rounded), clipped below at ``minimum``."""
        c = self.components[int(self._pick(rng, 1)[0])]
        if c.kind == "uniform":
            value = int(rng.integers(round(c.a), round(c.b), endpoint=True))
        else:
            value = round(rng.normal(c.a, c.b))
        return max(minimum, value)


def parse_mixture(spec: Any, source: str) -> Mixture:
    """A :class:`Mixture` from its config list; bad shapes or weights are an InputError at ``source``."""
    if not isinstance(spec, Sequence) or isinstance(spec, str) or not spec:
        raise InputError(source, "must be a non-empty list of mixture components")
    comps = []
    for n, item in enumerate(spec):
        where = f"{source}[{n}]"
        if not isinstance(item, Mapping) or "p" not in item:
            raise InputError(where, "must be a mapping with 'p' and one of 'uniform' or 'normal'")
        kinds = [k for k in ("uniform", "normal") if k in item]
        if len(kinds) != 1 or set(item) != {"p", kinds[0]}:
            raise InputError(where, "needs 'p' and exactly one of 'uniform: [low, high]' or "
                                    "'normal: [mean, sd]'")
        kind = kinds[0]
        pair = item[kind]
        if (not isinstance(pair, Sequence) or len(pair) != 2
                or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in pair)):
            raise InputError(f"{where}.{kind}", "must be a list of two numbers")
        a, b = float(pair[0]), float(pair[1])
        if kind == "uniform" and b < a:
            raise InputError(f"{where}.uniform", f"high ({b}) is below low ({a})")
        if kind == "normal" and b < 0:
            raise InputError(f"{where}.normal", f"standard deviation {b} is negative")
        p = item["p"]
        if not isinstance(p, int | float) or isinstance(p, bool) or p < 0:
            raise InputError(f"{where}.p", f"must be a non-negative number, got {p!r}")
        comps.append(Component(float(p), kind, a, b))
    total = sum(c.weight for c in comps)
    if abs(total - 1.0) > 1e-6:
        raise InputError(source, f"component weights sum to {total:g}, not 1")
    return Mixture(tuple(comps))
