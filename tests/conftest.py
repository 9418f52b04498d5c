"""Shared fixtures: the repository's config and the tiny rendered preset."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def config() -> dict:
    return yaml.safe_load((ROOT / "config.yaml").read_text())


@pytest.fixture(scope="session")
def tiny_preset(config) -> dict:
    return copy.deepcopy(config["render"]["presets"]["room-tiny"])


def copy_workflow(dest: Path) -> Path:
    """A copy of the workflow (Snakefile, workflow/, config.yaml) to run Snakemake in isolation."""
    import shutil

    dest.mkdir(parents=True, exist_ok=True)
    shutil.copy2(ROOT / "Snakefile", dest / "Snakefile")
    shutil.copy2(ROOT / "config.yaml", dest / "config.yaml")
    shutil.copytree(ROOT / "workflow", dest / "workflow",
                    ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info"))
    return dest


def snakemake(cwd: Path, *args: str, timeout: int = 900):
    """Run the snakemake of this interpreter's environment in ``cwd``; returns CompletedProcess."""
    import subprocess
    import sys

    exe = Path(sys.executable).with_name("snakemake")
    return subprocess.run([str(exe), *args], cwd=cwd, capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="session")
def tiny_run(tmp_path_factory) -> Path:
    """The whole workflow run once on the room-tiny preset in a temporary copy; returns its root."""
    root = copy_workflow(tmp_path_factory.mktemp("tiny") / "repo")
    run = snakemake(root, "--cores", "2", "--config", "dataset=room-tiny")
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    return root
