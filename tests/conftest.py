"""Shared fixtures: the repository's config and the tiny rendered preset."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
WORKFLOW_TESTS = Path(__file__).resolve().parent / "workflow"  # end-to-end tests: Snakemake runs
PIPELINE_FIXTURES = {"tiny_run", "tiny_dataset"}  # a test that asks for one runs the pipeline


def pytest_collection_modifyitems(config, items):
    """Mark slow every end-to-end test: those in tests/workflow/ and those using a pipeline run."""
    for item in items:
        if WORKFLOW_TESTS in Path(item.path).parents or PIPELINE_FIXTURES & set(
                getattr(item, "fixturenames", ())):
            item.add_marker(pytest.mark.slow)


@pytest.fixture(scope="session")
def config() -> dict:
    return yaml.safe_load((ROOT / "config.yaml").read_text())


@pytest.fixture(scope="session")
def tiny_preset(config) -> dict:
    return copy.deepcopy(config["render"]["presets"]["room-tiny"])


def copy_workflow(dest: Path) -> Path:
    """A copy of the workflow (Snakefile, workflow/, config.yaml) to run Snakemake in isolation.

    The copy's config.yaml decomposes only the first two k and eps of the regions grid: every
    region or landmark job costs seconds of interpreter start-up, and 2 x 2 settings per
    algorithm exercise the same code as the full grid. It cross-checks with both COLMAP mappers
    (the default runs the global one only), so that the tests cover the incremental one too.
    """
    import shutil

    dest.mkdir(parents=True, exist_ok=True)
    shutil.copy2(ROOT / "Snakefile", dest / "Snakefile")
    cfg = yaml.safe_load((ROOT / "config.yaml").read_text())
    cfg["regions"]["k"], cfg["regions"]["eps"] = cfg["regions"]["k"][:2], cfg["regions"]["eps"][:2]
    cfg["poses"]["colmap"]["mappers"] = ["incremental", "global"]
    (dest / "config.yaml").write_text(yaml.safe_dump(cfg, sort_keys=False))
    shutil.copytree(ROOT / "workflow", dest / "workflow",
                    ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info"))
    return dest


def snakemake(cwd: Path, *args: str, timeout: int = 900):
    """Run the snakemake of this interpreter's environment in ``cwd``; returns CompletedProcess."""
    import subprocess
    import sys

    exe = Path(sys.executable).with_name("snakemake")
    return subprocess.run([str(exe), *args], cwd=cwd, capture_output=True, text=True, timeout=timeout)


def user_dataset(source: Path, dest: Path) -> Path:
    """A user's dataset (images/, poses.csv, camera.yaml; no ground truth) copied from ``source``."""
    import shutil

    dest.mkdir(parents=True)
    shutil.copytree(source / "images", dest / "images")
    for name in ("poses.csv", "camera.yaml"):
        shutil.copy2(source / name, dest / name)
    return dest


@pytest.fixture(scope="session")
def tiny_dataset(tmp_path_factory) -> Path:
    """The room-tiny preset rendered once (render stage only); returns its data folder."""
    root = copy_workflow(tmp_path_factory.mktemp("tiny-render") / "repo")
    run = snakemake(root, "--cores", "2", "render", "--config", "dataset=room-tiny")
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    return root / "data" / "room-tiny"


@pytest.fixture(scope="session")
def tiny_run(tmp_path_factory) -> Path:
    """The whole workflow run once on the room-tiny preset in a temporary copy; returns its root."""
    root = copy_workflow(tmp_path_factory.mktemp("tiny") / "repo")
    run = snakemake(root, "--cores", "2", "--config", "dataset=room-tiny")
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    return root


def sha256(path: Path) -> str:
    """SHA-256 of a file's bytes. Every Parquet file must repeat byte for byte: no table holds a
    measured time (the localize and tracking stages put theirs in <table>.seconds.json)."""
    import hashlib

    return hashlib.sha256(path.read_bytes()).hexdigest()
