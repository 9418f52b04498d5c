"""Snakemake script of rule report_html: reports/<d>/index.html and its figures as PNG files."""

from pathlib import Path

import pyarrow as pa

from landmarkdb import stage
from landmarkdb.artifacts import read_json, read_parquet
from landmarkdb.dataset import read_poses
from landmarkdb.filtering import FILTER_STATS_SCHEMA
from landmarkdb.localize.queries import read_queries
from landmarkdb.logs import log
from landmarkdb.poses.tables import POSES_SCHEMA
from landmarkdb.report import ReportData, build_report
from landmarkdb.report.inputs import read_benchmarks


def localization_inputs(inp):
    """The query truth and the per-query tables of the localize stage, where it ran with truth."""
    if "query_poses" not in inp.keys():
        return {}
    queries = read_queries(Path(inp.query_poses).parent)
    truth = pa.table({"x": queries.truth_xy[:, 0], "y": queries.truth_xy[:, 1],
                      "yaw_deg": queries.truth_yaw_deg, "protocol": queries.protocol})
    return {"queries": truth, "localization": {Path(p).stem: read_parquet(p) for p in inp.localization}}


def main(snakemake):
    inp, out = snakemake.input, snakemake.output
    data = ReportData(
        dataset=snakemake.wildcards.dataset,
        metrics=read_json(inp.metrics),
        poses=read_poses(inp.poses, snakemake.params.snap),
        features=read_parquet(inp.features, ["image"]),
        fitted=read_parquet(inp.fitted, POSES_SCHEMA.names, POSES_SCHEMA),
        filter_stats=read_parquet(inp.filter_stats, FILTER_STATS_SCHEMA.names, FILTER_STATS_SCHEMA),
        visibility=read_parquet(inp.visibility, ["pose", "class"]),
        visibility_filtered=read_parquet(inp.filtered, ["pose", "class"]),
        regions={Path(p).stem: read_parquet(p) for p in inp.regions},
        benchmarks=read_benchmarks(snakemake.params.benchmarks),
        connectivity=snakemake.params.connectivity,
        graph=snakemake.params.graph,
        **localization_inputs(inp),
        tracking={Path(p).stem: read_parquet(p) for p in (inp.tracking if "tracking" in inp.keys() else [])},
    )
    report = build_report(data)
    report.write(out.html, out.figures)
    log.info("report: %d figures, %.1f MB of HTML", len(report.figures), len(report.html) / 1e6)


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
