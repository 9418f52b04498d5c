"""room-tiny end to end through a batch-scheduler executor, every job a detached process.

profiles/local-cluster drives snakemake-executor-plugin-cluster-generic with a submit script
that starts each job script in a session of its own and a status script that polls it: no job
can rely on the submitting Snakemake's memory or process. Its outputs must be those of a local
run, byte for byte (every Parquet file).
"""

from __future__ import annotations

import shutil

import pytest

from conftest import ROOT, copy_workflow, sha256, snakemake

pytestmark = pytest.mark.slow


def test_cluster_generic_run_is_byte_identical_to_local(tiny_run, tmp_path):
    root = copy_workflow(tmp_path / "repo")
    shutil.copytree(ROOT / "profiles", root / "profiles")
    run = snakemake(root, "--profile", "profiles/local-cluster", "--config", "dataset=room-tiny",
                    timeout=1800)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]

    spool = root / ".snakemake" / "local-cluster"
    statuses = {p.stem: p.read_text().strip() for p in spool.glob("*.rc")}
    assert len(statuses) >= 20, "jobs should have gone through submit.sh"
    assert set(statuses.values()) == {"0"}

    local, remote = tiny_run / "data" / "room-tiny", root / "data" / "room-tiny"
    names = sorted(p.relative_to(local) for p in local.rglob("*.parquet"))
    assert names == sorted(p.relative_to(remote) for p in remote.rglob("*.parquet"))
    differ = [str(n) for n in names if sha256(local / n) != sha256(remote / n)]
    assert not differ, f"differ from the local run: {differ}"
