"""Snakemake script of rule report_html: reports/<d>/index.html and its figures as PNG files."""

from pathlib import Path

from landmarkdb import stage
from landmarkdb.artifacts import read_parquet
from landmarkdb.dataset import read_poses
from landmarkdb.logs import log
from landmarkdb.report import ReportData, build_report
from landmarkdb.report.inputs import read_benchmarks, read_json


def main(snakemake):
    inp, out = snakemake.input, snakemake.output
    data = ReportData(
        dataset=snakemake.wildcards.dataset,
        metrics=read_json(inp.metrics),
        poses=read_poses(inp.poses, snakemake.params.snap),
        features=read_parquet(inp.features, ["image"]),
        fitted=read_parquet(inp.fitted),
        filter_stats=read_parquet(inp.filter_stats),
        visibility=read_parquet(inp.visibility, ["pose", "class"]),
        visibility_filtered=read_parquet(inp.filtered, ["pose", "class"]),
        regions={Path(p).stem: read_parquet(p) for p in inp.regions},
        benchmarks=read_benchmarks(snakemake.params.benchmarks),
        connectivity=snakemake.params.connectivity,
        graph=snakemake.params.graph,
    )
    report = build_report(data)
    report.write(out.html, out.figures)
    log.info("report: %d figures, %.1f MB of HTML", len(report.figures), len(report.html) / 1e6)


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
