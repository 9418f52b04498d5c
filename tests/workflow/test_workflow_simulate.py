"""End to end: `snakemake simulate` on 2 small worlds per setting in a temporary copy of the repo."""

from __future__ import annotations

import json

import pyarrow.parquet as pq
import pytest
import yaml

from conftest import copy_workflow, snakemake
from landmarkdb.artifacts import read_provenance
from landmarkdb.simulator.summary import THESIS_REGIONS

SMALL = {"rectangle": {"width_m": [{"p": 1.0, "normal": [12.0, 1.0]}],
                       "height_m": [{"p": 1.0, "normal": [10.0, 1.0]}]}}
STAR = {"star": {"sides": [{"p": 1.0, "uniform": [5, 6]}],
                 "radius_m": [{"p": 1.0, "normal": [6.0, 0.5]}], "angle_jitter": 0.5}}
OBSTACLES = [{"p": 1.0, "uniform": [1, 2]}]


@pytest.mark.slow
def test_simulate_target(tmp_path):
    root = copy_workflow(tmp_path / "repo")
    # two of the four settings (one per world shape) keep the job count, hence the runtime, small
    base = yaml.safe_load((root / "config.yaml").read_text())
    base["simulate"]["settings"] = {n: s for n, s in base["simulate"]["settings"].items()
                                    if s["setting"] in (1, 4)}
    (root / "config.yaml").write_text(yaml.safe_dump(base, sort_keys=False))
    overlay = {"simulate": {
        "worlds": 2, "worlds_per_chunk": 2,
        "optimum": {"worlds": 1, "window": 10, "time_limit_s": 20, "node_limit": 200000},
        "settings": {name: {"perimeter": SMALL if "rectangle" in s["perimeter"] else STAR,
                            "obstacles": {"count": OBSTACLES}}
                     for name, s in base["simulate"]["settings"].items()},
    }}
    (root / "overlay.yaml").write_text(yaml.safe_dump(overlay))
    run = snakemake(root, "simulate", "--cores", "2", "--configfile", "overlay.yaml")
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]

    sim = base["simulate"]
    algorithms = sim["algorithms"]
    table = pq.read_table(root / "data/sim/decompositions.parquet").to_pylist()
    whole = [r for r in table if r["instance"] == "world"]
    n_settings = len(sim["settings"])
    runs = 1 + len(sim["bounded_deltas"])  # the thesis's rule at delta, bounded holes at each
    assert len(whole) == n_settings * 2 * len(algorithms) * runs  # 2 worlds x algorithms x runs
    assert {(r["delta"], r["holes"]) for r in whole} == {
        (sim["delta"], "thesis"), *[(d, "bounded") for d in sim["bounded_deltas"]]}
    assert {r["world"] for r in whole} == {sim["first_world"], sim["first_world"] + 1}
    assert all(r["coverage"] == 1.0 and r["largest_hole"] == 0 for r in whole if r["delta"] == 0)
    assert all(r["largest_hole"] <= r["delta"] for r in whole if r["holes"] == "bounded")
    assert all(r["regions"] > 0 and r["seconds"] > 0 for r in whole)
    windows = [r for r in table if r["instance"] == "window"]
    assert len(windows) == n_settings * (len(algorithms) + 1)
    for r in windows:
        if r["optimum_status"] == "optimal" and r["algorithm"] != "MILP":
            assert r["optimum"] <= r["regions"]
    assert read_provenance(root / "data/sim/decompositions.parquet")["stage"] == "simulate"
    assert (root / "data/sim/worlds/rect-type1/0.parquet").is_file()
    assert not (root / "data/room").exists()  # the image pipeline did not run

    metrics = json.loads((root / "reports/sim/metrics.json").read_text())
    assert sorted(metrics["settings"]) == ["1", "4"]
    b2 = metrics["settings"]["1"]["algorithms"]["B.2"]
    assert b2["regions_thesis"] == THESIS_REGIONS[1]["B.2"]
    mine = [r["regions"] for r in whole if r["setting_id"] == 1 and r["algorithm"] == "B.2"
            and r["delta"] == sim["delta"] and r["holes"] == "thesis"]
    assert b2["regions_mean"] == pytest.approx(sum(mine) / len(mine))
    assert metrics["optimum"]["windows"] == n_settings
    tables = (root / "reports/sim/tables.md").read_text()
    assert "Table 8.2" in tables and "Table 8.3" in tables and "Table 8.4" in tables
    assert "(112.63)" not in tables and "(112.6)" in tables  # thesis numbers beside ours
    assert "### Holes bounded, delta = 9" in tables and "### Holes thesis, delta = 9" in tables
    assert set(metrics["settings"]["1"]["bounded"]) == {str(d) for d in sim["bounded_deltas"]}
    assert (root / "reports/sim/world.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
