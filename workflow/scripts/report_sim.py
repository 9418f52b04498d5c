"""Snakemake script of rule report_sim_html: reports/sim/index.html and its figures as PNG files."""

from pathlib import Path

from landmarkdb import stage
from landmarkdb.artifacts import read_json
from landmarkdb.logs import log
from landmarkdb.report.inputs import read_benchmarks
from landmarkdb.report.sim import build_sim_report


def main(snakemake):
    inp, out = snakemake.input, snakemake.output
    report = build_sim_report(read_json(inp.metrics), Path(inp.world).read_bytes(),
                              read_benchmarks(snakemake.params.benchmarks))
    report.write(out.html, out.figures)
    log.info("simulator report: %d figures, %.1f MB of HTML", len(report.figures), len(report.html) / 1e6)


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
