"""The simulation experiment of thesis §8.3 ([D0] Ch. 8, SPEC §5.3): every algorithm on every world.

* :func:`world_rows`: one measurement row per run (hole threshold δ and hole mode, "thesis" or
  "bounded", see ``decomposition.holes``) and algorithm of one world: regions, mean poses per region
  (after expansion, SPEC [U18]), features used (union of the landmarks), coverage of the
  k-coverable poses, the largest hole (poses of the largest connected patch of uncovered
  k-coverable poses), and the CPU seconds of the ``decompose`` call alone
  (``time.process_time``: the kernels are serial, and on a shared machine CPU time is steadier
  than wall time). Decompositions of worlds asked
  for (``check``) are verified with ``check_decomposition`` (an invalid one is a bug and raises);
  the check costs about half the time of the algorithms, so the pipeline verifies a sample.
* :func:`window` and :func:`optimum_rows`: the exact optimum (MILP, δ = 0) is out of reach on
  whole worlds, so it is computed on a square window of poses cut from a world (its visibility
  sets unchanged), where every algorithm runs at δ = 0 too; rows carry ``instance = "window"``.
* :func:`batch_table` / :func:`unbatch`: several worlds' visibility tables
  (``simulator.world_to_table``) as one Arrow table with a ``world`` column, and back.
* :class:`SimParams` and the three jobs of the experiment composed from the above:
  :func:`world_batch` (rule simulate_worlds), :func:`decompose_batch` (simulate_decompose) and
  :func:`optimum_batch` (simulate_optimum), plus :func:`plot_decomposition` (simulate_plot).
"""

from __future__ import annotations

import json
import time
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from ..decomposition import (Incidence, check_decomposition, components, coverage, decompose,
                            eps_covered, k_coverable)
from ..decomposition.colgen import ColgenParams
from ..decomposition.exact import solve_exact
from ..errors import InputError
from ..logs import log
from ..world import Decomposition, World
from .generate import WorldGeometry, generate_world, world_rng
from .settings import SettingParams, settings_from_config
from .table import META_KEY, world_from_table, world_to_table

CHECK_EVERY = 5  # decompose_batch verifies every decomposition of every 5th world of a batch

BATCH_KEY = b"landmarkdb.worlds"
EXACT = "MILP"  # the algorithm name of the exact optimum's own rows
ROW_SCHEMA = pa.schema([
    ("setting", pa.string()), ("setting_id", pa.int32()), ("world", pa.int32()),
    ("instance", pa.string()), ("poses", pa.int32()), ("features", pa.int32()),
    ("features_per_pose", pa.float64()), ("delta", pa.int32()), ("holes", pa.string()),
    ("algorithm", pa.string()), ("regions", pa.int32()), ("poses_per_region", pa.float64()),
    ("features_used", pa.int32()), ("coverage", pa.float64()), ("largest_hole", pa.int32()),
    ("seconds", pa.float64()), ("optimum", pa.int32()),
    ("optimum_status", pa.string()), ("optimum_bound", pa.float64()),
])


def _rng(seed: int, setting: int, world: int, stream: int) -> np.random.Generator:
    """Independent, reproducible streams per world and use (0: window, 1 + i: algorithm i)."""
    return np.random.default_rng([seed, setting, world, stream])


def algorithm_rng(seed: int, setting: int, world: int, index: int) -> np.random.Generator:
    """The tie-breaking Generator of the ``index``-th configured algorithm on a world."""
    return _rng(seed, setting, world, 1 + index)


def warm_up(algorithms: Sequence[str], k: int, eps: int) -> None:
    """Run every algorithm and the exact solver once on a tiny world, so that loading the numba
    kernels is not timed as part of the first world."""
    tiny = World.from_sets([(i, i + 1) for i in range(5)], [set(range(k + 1))] * 6)
    for algorithm in algorithms:
        for holes in ("thesis", "bounded"):
            decompose(tiny, algorithm, k, eps, 1, holes=holes)
    solve_exact(tiny, k, eps, time_limit=10.0)


def _stats(world: World, need: np.ndarray, dec: Decomposition, eps: int) -> dict:
    """Measurement fields; ``need`` is the k-coverable mask (``decomposition.coverage``'s
    definition, with the reduced instance computed once per world)."""
    used = np.unique(np.concatenate(dec.features)) if len(dec) else np.zeros(0)
    covered = eps_covered(world, list(dec.regions), eps)
    holes = components(Incidence.from_world(world), np.flatnonzero(need & ~covered))
    return {
        "regions": len(dec),
        "poses_per_region": float(np.mean([len(r) for r in dec.regions])) if len(dec) else None,
        "features_used": int(len(used)),
        "coverage": float((need & covered).sum() / need.sum()) if need.any() else 1.0,
        "largest_hole": max((len(h) for h in holes), default=0),
    }


def measure(world: World, need: np.ndarray, algorithm: str, k: int, eps: int, delta: int,
            holes: str, phi: float, rng: np.random.Generator, check: bool,
            improve: ColgenParams | None = None) -> dict:
    """Run and time one algorithm; its measurement fields (``need``: the k-coverable mask;
    ``improve``: the improvement phase of ``decompose``)."""
    start = time.process_time()
    dec = decompose(world, algorithm, k, eps, delta, rng=rng, phi=phi, holes=holes, improve=improve)
    seconds = time.process_time() - start
    if check:
        problems = check_decomposition(world, dec, k, eps, delta, holes)
        if problems:
            raise RuntimeError(f"{algorithm} gave an invalid decomposition: {'; '.join(problems)}")
    return {**_stats(world, need, dec, eps), "seconds": seconds}


def _base(name: str, setting: int, w: int, instance: str, world: World) -> dict:
    per_pose = np.diff(sp.csr_array(world.visibility).indptr)
    return {"setting": name, "setting_id": setting, "world": w, "instance": instance,
            "poses": world.n_poses, "features": world.n_features,
            "features_per_pose": float(per_pose.mean()) if world.n_poses else 0.0,
            "optimum": None, "optimum_status": None, "optimum_bound": None}


def world_rows(name: str, setting: int, w: int, world: World, algorithms: Sequence[str], k: int,
               eps: int, runs: Sequence[tuple[int, str]], phi: float, seed: int,
               check: bool, improve: ColgenParams | None = None) -> list[dict]:
    """Measurement rows of every algorithm in every (δ, hole mode) run on one whole world."""
    base = _base(name, setting, w, "world", world)
    need = k_coverable(world, k, eps)
    rows = []
    for delta, holes in runs:
        for i, algorithm in enumerate(algorithms):
            fields = measure(world, need, algorithm, k, eps, delta, holes, phi,
                             algorithm_rng(seed, setting, w, i), check, improve)
            rows.append({**base, "delta": delta, "holes": holes, "algorithm": algorithm, **fields})
    return rows


def window(world: World, grid_ij: np.ndarray, side: int, rng: np.random.Generator) -> World:
    """The poses of ``world`` in a side x side square of grid cells centred on a random pose (the
    largest connected part of them), with their edges and visibility sets; features nobody there
    sees are dropped."""
    origin = grid_ij[rng.integers(len(grid_ij))] - side // 2
    inside = np.flatnonzero(((grid_ij >= origin) & (grid_ij < origin + side)).all(axis=1))
    adj = sp.csr_array(world.adjacency)[inside][:, inside]
    _, label = connected_components(adj, directed=False)
    keep = inside[label == np.argmax(np.bincount(label))] if len(inside) else inside
    vis = sp.csr_array(world.visibility)[keep]
    seen = np.unique(vis.indices)
    positions = world.positions[keep] if world.positions is not None else None
    return World(sp.csr_array(sp.csr_array(world.adjacency)[keep][:, keep]),
                 sp.csr_array(vis[:, seen]), positions)


def optimum_rows(name: str, setting: int, w: int, world: World, grid_ij: np.ndarray, side: int,
                 algorithms: Sequence[str], k: int, eps: int, phi: float, seed: int,
                 time_limit: float, node_limit: int, improve: ColgenParams | None = None
                 ) -> list[dict]:
    """The exact optimum of a window of one world at δ = 0 and every algorithm on that window.

    Each row carries the optimum (when a solution exists) and the MILP status; the row of
    algorithm ``EXACT`` describes the MILP itself (seconds: candidate search plus MILP).
    """
    sub = window(world, grid_ij, side, _rng(seed, setting, w, 0))
    need = k_coverable(sub, k, eps)
    res = solve_exact(sub, k, eps, time_limit=time_limit, node_limit=node_limit)
    base = {**_base(name, setting, w, "window", sub), "delta": 0, "holes": "bounded",
            "optimum": res.regions,
            "optimum_status": res.status, "optimum_bound": res.bound}
    exact = {"regions": None, "poses_per_region": None, "features_used": None, "coverage": None,
             "largest_hole": None}
    if res.decomposition is not None:
        problems = check_decomposition(sub, res.decomposition, k, eps, 0)
        if problems:
            raise RuntimeError(f"the MILP gave an invalid decomposition: {'; '.join(problems)}")
        exact = _stats(sub, need, res.decomposition, eps)
    rows = [{**base, "algorithm": EXACT, **exact,
             "seconds": res.candidate_seconds + res.milp_seconds}]
    for i, algorithm in enumerate(algorithms):
        fields = measure(sub, need, algorithm, k, eps, 0, "bounded", phi,
                         algorithm_rng(seed, setting, w, i), True, improve)
        rows.append({**base, "algorithm": algorithm, **fields})
    return rows


def rows_table(rows: list[dict]) -> pa.Table:
    """Measurement rows as a table of ``ROW_SCHEMA``."""
    return pa.Table.from_pylist(rows, schema=ROW_SCHEMA)


def batch_table(tables: Sequence[tuple[int, pa.Table]]) -> pa.Table:
    """Several ``world_to_table`` tables (world index, table) stacked with a ``world`` column."""
    parts, counts = [], {}
    for w, table in tables:
        counts[str(w)] = json.loads(table.schema.metadata[META_KEY])["n_features"]
        table = table.replace_schema_metadata(None)
        parts.append(table.add_column(0, "world", pa.array(np.full(table.num_rows, w), pa.int32())))
    out = pa.concat_tables(parts)
    return out.replace_schema_metadata({BATCH_KEY: json.dumps({"n_features": counts}).encode()})


def unbatch(table: pa.Table, source: str) -> Iterator[tuple[int, World, np.ndarray]]:
    """(world index, World, grid indices) of every world of a :func:`batch_table` table."""
    meta = table.schema.metadata or {}
    if BATCH_KEY not in meta or "world" not in table.column_names:
        raise InputError(source, "not a batch of simulated worlds (no 'world' column or metadata)")
    counts = json.loads(meta[BATCH_KEY])["n_features"]
    for key in sorted(counts, key=int):
        w = int(key)
        sub = table.filter(pc.equal(table.column("world"), w)).drop_columns(["world"])
        sub = sub.replace_schema_metadata({META_KEY: json.dumps({"n_features": counts[key]}).encode()})
        world, ij = world_from_table(sub, f"{source} (world {w})")
        yield w, world, ij


@dataclass(frozen=True)
class SimParams:
    """The ``simulate`` config section as the experiment's jobs use it."""

    settings: Mapping[str, SettingParams]
    seed: int
    algorithms: tuple[str, ...]
    k: int
    eps: int
    delta: int
    bounded_deltas: tuple[int, ...]
    phi: float
    first_world: int
    optimum_worlds: int
    window: int
    time_limit_s: float
    node_limit: int
    improve: ColgenParams | None  # our algorithm's improvement phase (config.yaml decomposition.improve)

    @classmethod
    def from_config(cls, sim: Mapping[str, Any], improve: Mapping[str, Any] | None) -> "SimParams":
        """From config.yaml's ``simulate`` and ``decomposition.improve`` sections."""
        opt = sim["optimum"]
        return cls(settings_from_config(sim), int(sim["seed"]), tuple(sim["algorithms"]), int(sim["k"]),
                   int(sim["eps"]), int(sim["delta"]), tuple(int(d) for d in sim["bounded_deltas"]),
                   float(sim["phi"]), int(sim["first_world"]), int(opt["worlds"]), int(opt["window"]),
                   float(opt["time_limit_s"]), int(opt["node_limit"]), ColgenParams.from_config(improve))

    def setting(self, name: str, source: str = "config.yaml:simulate.settings") -> SettingParams:
        """The setting called ``name``; an error naming ``source`` when there is none."""
        if name not in self.settings:
            raise InputError(source, f"no setting named {name!r}")
        return self.settings[name]

    @property
    def runs(self) -> list[tuple[int, str]]:
        """The (δ, hole mode) runs: the thesis's rule at ``delta`` (Table 8.2), then bounded holes
        at each of ``bounded_deltas``."""
        return [(self.delta, "thesis"), *[(d, "bounded") for d in self.bounded_deltas]]

    def world(self, name: str, w: int) -> tuple[World, WorldGeometry]:
        """World ``w`` of setting ``name``: the same world in any batch and any benchmark."""
        params = self.setting(name)
        return generate_world(params, world_rng(self.seed, params.setting, w))


def world_batch(params: SimParams, name: str, worlds: Iterable[int]) -> pa.Table:
    """The worlds ``worlds`` of setting ``name`` as one :func:`batch_table` table."""
    tables = []
    for w in worlds:
        world, geometry = params.world(name, w)
        log.info("%s world %d: %d poses, %d features", name, w, world.n_poses, world.n_features)
        tables.append((w, world_to_table(world, geometry)))
    return batch_table(tables)


def decompose_batch(params: SimParams, name: str, batch: pa.Table, source: str) -> pa.Table:
    """Rows of every algorithm in every (δ, hole mode) run on every world of a batch of setting
    ``name``; the decompositions of every ``CHECK_EVERY``-th world are verified."""
    setting = params.setting(name).setting
    warm_up(params.algorithms, params.k, params.eps)
    rows = []
    for n, (w, world, _) in enumerate(unbatch(batch, source)):
        new = world_rows(name, setting, w, world, params.algorithms, params.k, params.eps, params.runs,
                         params.phi, params.seed, n % CHECK_EVERY == 0, params.improve)
        log.info("%s world %d: %s", name, w, ", ".join(
            f"{r['algorithm']}@{r['holes']} {r['delta']} {r['regions']}" for r in new))
        rows += new
    return rows_table(rows)


def optimum_batch(params: SimParams, name: str, batches: Iterable[tuple[str, pa.Table]]) -> pa.Table:
    """Rows of the exact optimum and every algorithm on a window of each of the first
    ``optimum_worlds`` reported worlds found in ``batches`` ((source, table) pairs)."""
    setting = params.setting(name).setting
    warm_up(params.algorithms, params.k, params.eps)
    rows = []
    for source, batch in batches:
        for w, world, ij in unbatch(batch, source):
            if w >= params.first_world + params.optimum_worlds:
                continue
            new = optimum_rows(name, setting, w, world, ij, params.window, params.algorithms, params.k,
                               params.eps, params.phi, params.seed, params.time_limit_s, params.node_limit,
                               params.improve)
            exact = next(r for r in new if r["algorithm"] == EXACT)
            log.info("%s world %d window (%d poses): %s %s regions in %.1f s; %s", name, w,
                     exact["poses"], exact["optimum_status"], exact["optimum"], exact["seconds"],
                     ", ".join(f"{r['algorithm']} {r['regions']}" for r in new if r is not exact))
            rows += new
    return rows_table(rows)


def plot_decomposition(params: SimParams, name: str, w: int, algorithm: str):
    """Figure of world ``w`` of setting ``name`` with ``algorithm``'s decomposition (reports/sim/world.png)."""
    from .plot import plot_world  # matplotlib only where a figure is drawn

    if algorithm not in params.algorithms:
        raise InputError("config.yaml:simulate.plot.algorithm", f"{algorithm!r} is not one of simulate.algorithms")
    setting = params.setting(name, "config.yaml:simulate.plot.setting").setting
    world, geometry = params.world(name, w)
    rng = algorithm_rng(params.seed, setting, w, params.algorithms.index(algorithm))
    dec = decompose(world, algorithm, params.k, params.eps, params.delta, rng=rng, phi=params.phi,
                    improve=params.improve)
    title = (f"setting {setting} ({name}), world {w}: {algorithm}, {len(dec)} regions, coverage "
             f"{coverage(world, dec, params.k, params.eps):.2f} (k={params.k}, eps={params.eps}, "
             f"holes bounded by delta={params.delta})")
    return plot_world(world, geometry, dec, title=title)
