"""Interrupted and repeated runs on room-tiny: byte-identical outputs, exact reruns, provenance.

Each run here uses a copy of the code of the session's ``tiny_run``, package included (through
PYTHONPATH), not the working tree, which may change meanwhile: every comparison is between runs
of the very same workflow.
"""

from __future__ import annotations

import glob
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest
import yaml

from conftest import sha256
from landmarkdb.artifacts import DIGEST_KEY, SIDECAR_SUFFIX, checksum, read_provenance, verify_file

DATA = "data/room-tiny"
# The non-Parquet artifacts that hold measured times (stage summaries, metrics with seconds, the
# report's times section and figure), so that two runs give other bytes (README, Same config, same bytes)
TIMED = {*(f"{DATA}/metrics/{name}.json" for name in ("poses", "localization", "tracking")),
         "reports/room-tiny/metrics.json", "reports/room-tiny/index.html",
         "reports/room-tiny/figures/stage_times.png"}


def timed(artifact: str) -> bool:
    """Whether an artifact holds measured times: the poses stage's JSON summaries (per COLMAP
    component too), the localization/tracking timing sidecars, and TIMED."""
    return (artifact in TIMED or artifact.endswith(".seconds.json")
            or (artifact.startswith(f"{DATA}/poses/") and artifact.endswith(".json")))


TINY = ("--config", "dataset=room-tiny")


def copy_code(run: Path, dest: Path) -> Path:
    """A fresh workflow directory with the Snakefile, config and workflow/ of ``run``."""
    dest.mkdir(parents=True)
    for name in ("Snakefile", "config.yaml"):
        shutil.copy2(run / name, dest / name)
    shutil.copytree(run / "workflow", dest / "workflow")
    return dest


def copy_run(run: Path, dest: Path) -> Path:
    """A copy of a finished run: code, data, reports and Snakemake's metadata (mtimes kept)."""
    return Path(shutil.copytree(run, dest, symlinks=True))


def env(root: Path) -> dict[str, str]:
    """The environment of a run in ``root``: its own copy of the package first on the path."""
    return {**os.environ, "PYTHONPATH": str(root / "workflow")}


def snakemake(root: Path, *args: str, timeout: int = 900) -> subprocess.CompletedProcess:
    """Run snakemake in ``root`` with its own package."""
    exe = Path(sys.executable).with_name("snakemake")
    return subprocess.run([str(exe), *args], cwd=root, env=env(root), capture_output=True, text=True,
                          timeout=timeout)


def sha256s(root: Path, pattern: str = "**/*.parquet") -> dict[str, str]:
    """SHA-256 of the bytes of every non-hidden file matching ``pattern`` under data/room-tiny."""
    base = root / DATA
    out = {}
    for f in sorted(base.glob(pattern)):
        rel = f.relative_to(base)
        if f.is_file() and not any(part.startswith(".") for part in rel.parts):
            out[rel.as_posix()] = sha256(f)
    return out


def sidecar_records(root: Path) -> dict[str, dict]:
    """Artifact -> its digest record, for every non-Parquet artifact of room-tiny (data/ and
    reports/), each checked against its content (artifacts.verify_file)."""
    out = {}
    for base in (root / DATA, root / "reports" / "room-tiny"):
        for side in sorted(base.rglob(f"*{SIDECAR_SUFFIX}")):
            artifact = side.with_name(side.name[: -len(SIDECAR_SUFFIX)])
            out[artifact.relative_to(root).as_posix()] = verify_file(artifact)
    return out


def planned(root: Path, *args: str) -> dict[str, int]:
    """Rule -> job count of the plan of ``snakemake -n``."""
    dry = snakemake(root, "-n", "--cores", "2", *args)
    out = dry.stdout + dry.stderr
    assert dry.returncode == 0, out[-3000:]
    if "Nothing to be done" in out:
        return {}
    table = out.split("Job stats:", 1)[1].split("total", 1)[0]
    return {m[1]: int(m[2]) for m in re.finditer(r"^(\w+)\s+(\d+)\s*$", table, re.M)}


def overlay(path: Path, values: dict) -> str:
    path.write_text(yaml.safe_dump(values))
    return str(path)


def start(root: Path, *args: str) -> subprocess.Popen:
    """snakemake --cores 2 in its own process group (so that one signal reaches every job)."""
    exe = Path(sys.executable).with_name("snakemake")
    with open(root / f"snakemake-{time.monotonic_ns()}.out", "w") as log:  # the child keeps it open
        return subprocess.Popen([str(exe), "--cores", "2", *args, *TINY], cwd=root, env=env(root),
                                stdout=log, stderr=subprocess.STDOUT, start_new_session=True)


def wait_for(root: Path, pattern: str, proc: subprocess.Popen, timeout: float = 600) -> None:
    """Poll until a file matching ``pattern`` exists (fail if snakemake ends first)."""
    end = time.monotonic() + timeout
    while not glob.glob(str(root / pattern)):
        assert proc.poll() is None, f"snakemake ended (status {proc.returncode}) before {pattern}"
        assert time.monotonic() < end, f"no {pattern} after {timeout} s"
        time.sleep(0.1)


def settings(cfg: dict, grid: str = "poses") -> int:
    """Number of decomposition settings (algorithm x k x eps) of a config: pose-level, or
    view-level (regions.views) with ``grid`` "views"."""
    r = cfg["regions"] if grid == "poses" else cfg["regions"]["views"]
    return len(r["algorithms"]) * len(r["k"]) * len(r["eps"])


@pytest.fixture(scope="module")
def cfg(tiny_run) -> dict:
    """The config the runs here use (that of tiny_run's copy)."""
    return yaml.safe_load((tiny_run / "config.yaml").read_text())


def interrupt(proc: subprocess.Popen, sig: signal.Signals) -> None:
    os.killpg(proc.pid, sig)
    proc.wait(timeout=120)


def state(root: Path) -> dict:
    """What an interrupt left behind: unreadable (partial) Parquet files, Snakemake's locks, and
    processes still running in the run's directory."""
    unreadable = []
    for f in (root / DATA).rglob("*.parquet"):
        if not f.name.startswith("."):
            try:
                pq.read_metadata(f)
            except Exception:  # noqa: BLE001 (any failure means a partial file)
                unreadable.append(str(f.relative_to(root)))
    alive = []
    for p in glob.glob("/proc/[0-9]*"):
        try:
            if os.readlink(f"{p}/cwd").startswith(str(root)):
                alive.append(p)
        except OSError:
            pass
    locks = root / ".snakemake" / "locks"
    return {"unreadable": unreadable, "locks": sorted(os.listdir(locks)) if locks.is_dir() else [],
            "alive": alive}


@pytest.fixture(scope="module")
def interrupted_run(tiny_run, tmp_path_factory):
    """room-tiny run from scratch with two interruptions, resumed the documented way.

    1. SIGKILL to the whole process group while SIFT is running: the heaviest of features,
       classes and poses (benchmark TSVs of room-tiny: 27-29 s of job time against 19-23 s for
       classes without the truth scoring and 11-28 s for poses, by machine load; on room SIFT
       took 12 min of job time, the classes stage under 1 min).
    2. `--unlock`, rerun with `--rerun-incomplete`, SIGTERM while the poses stage runs.
    3. Rerun with `--rerun-incomplete` to the end.
    4. `--delete-temp-output`: Snakemake defers deleting temp files (SIFT chunks, class blocks)
       while a checkpoint (the COLMAP components) is pending, so the interrupted runs leave them.
    """
    root = copy_code(tiny_run, tmp_path_factory.mktemp("interrupted") / "repo")
    seen = {}
    proc = start(root)
    wait_for(root, f"{DATA}/features/chunk_*.parquet", proc)  # one chunk done, others running
    interrupt(proc, signal.SIGKILL)
    seen["kill"] = state(root)
    seen["kill"]["features_done"] = (root / DATA / "features.parquet").exists()
    seen["locked_rerun"] = snakemake(root, "--cores", "2", "--rerun-incomplete", *TINY)
    seen["unlock"] = snakemake(root, "--unlock", "--cores", "1", *TINY)
    proc = start(root, "--rerun-incomplete")
    wait_for(root, f"{DATA}/logs/poses/colmap_database.log", proc)
    interrupt(proc, signal.SIGTERM)
    seen["term"] = state(root)
    seen["term"]["database"] = (root / DATA / "colmap" / "databases").exists()
    seen["term"]["poses_done"] = (root / DATA / "poses.parquet").exists()
    seen["final"] = snakemake(root, "--cores", "2", "--rerun-incomplete", *TINY)
    seen["temp_left"] = sorted(p.relative_to(root / DATA).as_posix() for pattern in (
        "features/chunk_*.parquet", "classes/block_*.parquet") for p in (root / DATA).glob(pattern))
    seen["delete_temp"] = snakemake(root, "--delete-temp-output", "--cores", "1", *TINY)
    return root, seen


def test_interrupted_runs_leave_no_partial_artifacts(interrupted_run):
    _, seen = interrupted_run
    kill, term = seen["kill"], seen["term"]
    assert not kill["features_done"], "the kill came too late to interrupt SIFT"
    assert kill["unreadable"] == [] and kill["alive"] == []
    # SIGKILL leaves Snakemake's lock behind: even with --rerun-incomplete the next run refuses
    # until --unlock (README)
    assert kill["locks"], "expected Snakemake's lock to survive SIGKILL"
    locked = seen["locked_rerun"]
    assert locked.returncode != 0 and "LockException" in locked.stderr and "--unlock" in locked.stderr
    assert seen["unlock"].returncode == 0, seen["unlock"].stderr[-2000:]
    # SIGTERM: Snakemake stops its jobs, deletes their outputs and releases the lock
    assert not term["poses_done"]
    assert term["unreadable"] == [] and term["alive"] == [] and term["locks"] == []
    assert not term["database"], "the half-written COLMAP databases of the killed job must be gone"
    final = seen["final"]
    assert final.returncode == 0, final.stdout[-3000:] + final.stderr[-3000:]
    deleted = seen["delete_temp"]
    assert deleted.returncode == 0, deleted.stderr[-2000:]
    assert all(f"Deleting {DATA}/{name}" in deleted.stdout + deleted.stderr for name in seen["temp_left"])


def test_same_config_gives_byte_identical_outputs(tiny_run, interrupted_run):
    """Two independent runs in two directories (one interrupted twice and resumed) give the same
    bytes for every Parquet file of every stage, and for the COLMAP database and models."""
    root, _ = interrupted_run
    ours, theirs = sha256s(tiny_run), sha256s(root)
    records = {f: read_provenance(tiny_run / DATA / f) for f in ours}  # each digest checked
    assert all(rec[DIGEST_KEY] for rec in records.values())
    stages = {rec["stage"] for rec in records.values()}
    assert {"render", "features", "classes", "poses", "filter", "regions", "landmarks"} <= stages
    assert ours.keys() == theirs.keys()
    differ = [f for f in ours if ours[f] != theirs[f]]
    assert differ == [], f"not byte-identical: {differ}"
    colmap = sha256s(tiny_run, "colmap/**/*")
    assert colmap and colmap == sha256s(root, "colmap/**/*")
    # every other artifact (JSON, HTML, PNG, CSV, folders) has a digest sidecar in both runs, its
    # content matches it, and the digests agree except where timings are part of the content
    ours, theirs = sidecar_records(tiny_run), sidecar_records(root)
    assert ours.keys() == theirs.keys()
    for name in ("data/room-tiny/images", "data/room-tiny/metrics/classes.json", "reports/room-tiny/index.html",
                 "reports/room-tiny/metrics.json", "data/room-tiny/colmap/0/incremental"):
        assert name in ours
    differ = {f for f in ours if ours[f][DIGEST_KEY] != theirs[f][DIGEST_KEY]}
    assert all(timed(f) for f in differ), f"not byte-identical: {sorted(f for f in differ if not timed(f))}"


def test_resumed_run_passes_the_audit(interrupted_run):
    """Every artifact of the twice interrupted and resumed run matches its digest, its recorded
    inputs and config.yaml (python -m landmarkdb.audit)."""
    root, _ = interrupted_run
    run = subprocess.run([sys.executable, "-m", "landmarkdb.audit", DATA], cwd=root, env=env(root),
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    assert run.stdout.rstrip().endswith("all ok")


def test_changed_parameter_changes_exactly_the_downstream_artifacts(tiny_run, cfg, tmp_path):
    """filter.min_poses: the plan is filtering and everything after it; running the filter and one
    decomposition setting (all the region jobs would take long) changes exactly their
    artifacts, and the rest of the plan remains."""
    root = copy_run(tiny_run, tmp_path / "repo")
    assert planned(root, *TINY) == {}
    n = settings(cfg)
    min_poses = 4
    assert min_poses != cfg["filter"]["min_poses"]
    change = ("--configfile", overlay(tmp_path / "filter.yaml", {"filter": {"min_poses": min_poses}}))
    downstream = planned(root, *change, *TINY)
    # the decompositions (the grid's, plus any a tracking database names), what is made from them
    # (landmark and tracking databases, localization), metrics and report; nothing upstream
    assert set(downstream) <= {"filter_visibility", "decompose", "decompose_views", "landmarks",
                               "localize_setting", "localize_metrics", "tracking_database",
                               "tracking_switching", "tracking_metrics", "metrics", "report_html",
                               "all"}, downstream
    assert downstream["filter_visibility"] == 1
    assert downstream["decompose_views"] == settings(cfg, "views")
    # every landmark database has its decomposition; a tracking database may add a decomposition
    # that no landmark database needs (the trackers read the regions themselves)
    assert downstream["decompose"] + downstream["decompose_views"] >= downstream["landmarks"] >= n

    r = cfg["regions"]
    setting = f"{r['algorithms'][0]}_k{r['k'][0]}_e{r['eps'][0]}"
    before = sha256s(root)
    run = snakemake(root, "filter", f"{DATA}/landmarks/{setting}.parquet", "--cores", "2", *change,
                    *TINY)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    after = sha256s(root)
    assert after.keys() == before.keys()
    changed = {f for f in before if before[f] != after[f]}
    assert changed == {"visibility_filtered.parquet", "filter_stats.parquet",
                       f"regions/{setting}.parquet", f"landmarks/{setting}.parquet"}
    data = root / DATA
    for name in ("visibility_filtered.parquet", "filter_stats.parquet"):
        assert read_provenance(data / name)["params"]["min_poses"] == min_poses
        was = read_provenance(tiny_run / DATA / name)["params"]["min_poses"]
        assert was == cfg["filter"]["min_poses"]
    assert not pq.read_table(data / "filter_stats.parquet").equals(
        pq.read_table(tiny_run / DATA / "filter_stats.parquet")), "the filter should decide differently"
    regions = read_provenance(data / "regions" / f"{setting}.parquet")
    assert regions["inputs"]["visibility"]["sha256"] == checksum(data / "visibility_filtered.parquet")
    rest = {**downstream, "filter_visibility": 0, "decompose": downstream["decompose"] - 1,
            "landmarks": downstream["landmarks"] - 1}
    assert planned(root, *change, *TINY) == {r: n for r, n in rest.items() if n}


def test_different_seed_changes_only_the_documented_artifacts(tiny_run, cfg, tmp_path):
    """poses.seed reruns the COLMAP and fitting jobs (and the landmark databases, which carry the
    fitted poses); regions.seed only the decompositions and landmark databases (README). The
    poses stage is run with the new seed; the landmark databases would follow it."""
    root = copy_run(tiny_run, tmp_path / "repo")
    n, after_report = settings(cfg), {"metrics": 1, "report_html": 1, "all": 1}
    seed = cfg["regions"]["seed"] + 1
    regions_seed = ("--configfile", overlay(tmp_path / "rs.yaml", {"regions": {"seed": seed}}))
    # the decompositions (those of the regions grid, plus any a tracking database names) and what
    # is made from them: landmark and tracking databases, localization, metrics, report
    plan = planned(root, *regions_seed, *TINY)
    assert set(plan) <= {"decompose", "decompose_views", "landmarks", "localize_setting", "localize_metrics",
                         "tracking_database", "tracking_switching", "tracking_metrics", *after_report}, plan
    assert plan["decompose"] >= n and plan["decompose_views"] == settings(cfg, "views")
    assert plan["landmarks"] >= n and plan["metrics"] == 1
    seed = cfg["poses"]["seed"] + 1
    poses_seed = ("--configfile", overlay(tmp_path / "ps.yaml", {"poses": {"seed": seed}}))
    plan = planned(root, *poses_seed, *TINY)
    # COLMAP: the databases (a checkpoint) and one merge per mapper; the mapper jobs of each
    # image-graph component are planned only once the checkpoint has run again (a dry run cannot
    # look past a checkpoint that reruns), and the run below shows that they rerun
    components = len(json.loads((root / DATA / "colmap" / "components.json").read_text())["components"])
    fitting = {"poses_colmap_database": 1, "poses_ours": 1, "poses_refine": 1,
               "poses_colmap_map": None, "poses_colmap_merge": 2, "poses_gather": 1}
    assert {r: plan.get(r) for r in fitting} == fitting
    assert plan["landmarks"] >= n and not {"decompose", "decompose_views"} & set(plan)  # the decompositions need no poses
    assert not set(plan) & {"render_dataset", "features_chunk", "classes_match", "poses_pairs",
                            "filter_visibility", "render_queries", "query_features"}, plan
    before = sha256s(root)
    run = snakemake(root, "poses", "--cores", "2", *poses_seed, *TINY)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    after = sha256s(root)
    changed = {f for f in before if before[f] != after[f]}
    assert changed == {"poses/ours.parquet", "poses/ours_refined.parquet",
                       "poses/colmap_incremental.parquet", "poses/colmap_global.parquet",
                       "poses.parquet", *(f"poses/colmap_{m}/{k}.parquet" for m in ("incremental", "global")
                                          for k in range(components))}
    assert read_provenance(root / DATA / "poses/ours.parquet")["params"]["seed"] == seed
