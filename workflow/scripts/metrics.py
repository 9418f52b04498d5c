"""Snakemake script of rule metrics: merge the stages' fragments into reports/<d>/metrics.json, with
the run's stage times (per-rule CPU and wall, critical path, predicted wall for N workers)."""

import json

from landmarkdb import stage
from landmarkdb.artifacts import write_text
from landmarkdb.logs import log
from landmarkdb.report.metrics import merge_fragments
from landmarkdb.report.inputs import read_benchmark_records
from landmarkdb.report.jobgraph import snakemake_job_graph
from landmarkdb.report.times import stage_time_metrics


def main(snakemake):
    merged = merge_fragments(snakemake.input)
    p = snakemake.params
    graph = snakemake_job_graph(p.snakefile, snakemake.config, [snakemake.output[0]], p.benchmarks)
    merged["stage_times"] = stage_time_metrics(graph, read_benchmark_records(p.benchmarks), p.workers)
    cp = merged["stage_times"]["critical_path"]
    log.info("stage times: %d jobs, critical path %.0f s over %d jobs", len(graph.jobs), cp["wall_s"],
             len(cp["jobs"]))
    write_text(snakemake.output[0], json.dumps(merged, indent=1, sort_keys=True) + "\n")


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
