"""End to end: Snakemake itself refuses a bad config value before planning any job, naming the key."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_snakemake_stops_on_bad_value(tmp_path):
    overlay = tmp_path / "bad.yaml"
    overlay.write_text("render:\n  presets:\n    room-tiny:\n      grid:\n        spacing: -0.25\n")
    snakemake = Path(sys.executable).with_name("snakemake")
    run = subprocess.run([str(snakemake), "-n", "--configfile", str(overlay), "--config", "dataset=room-tiny"],
                         cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert run.returncode != 0
    assert "render.presets.room-tiny.grid.spacing" in run.stdout + run.stderr
