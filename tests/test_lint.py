"""Lint as part of the test command: ruff, snakefmt and Snakemake's own linter find nothing.

The one accepted Snakemake finding is "Specify a conda environment or container for each rule":
every rule runs in the one pip-installed environment of pyproject.toml (README, "Software
environment"), which is what the finding asks to document.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

from conftest import ROOT

BIN = Path(sys.executable).parent
ACCEPTED = {"Specify a conda environment or container for each rule."}


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(BIN / args[0]), *args[1:]], cwd=ROOT, capture_output=True, text=True,
                          timeout=300)


def test_ruff_finds_nothing():
    out = run("ruff", "check", "--no-cache", ".")
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]


def test_rule_files_are_snakefmt_formatted():
    out = run("snakefmt", "--check", "Snakefile", "workflow/rules")
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]


def test_snakemake_lint_finds_only_the_documented_environment_finding():
    out = run("snakemake", "--lint")
    text = out.stdout + out.stderr
    titles = set(re.findall(r"^\s*\* (.+?):$", text, re.MULTILINE))
    assert "Lints for" not in text or titles, text[-3000:]  # findings were parsed, not missed
    assert titles <= ACCEPTED, text[-3000:]
    assert "Software environment" in (ROOT / "README.md").read_text()
