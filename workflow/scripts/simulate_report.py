"""Snakemake script of rule simulate_report: Tables 8.2-8.4 beside the thesis's and metrics.json."""

import json

from landmarkdb import stage
from landmarkdb.artifacts import read_parquet, write_text
from landmarkdb.simulator.summary import summarise, tables_markdown


def main(snakemake):
    sim = snakemake.params.simulate
    metrics = summarise(read_parquet(snakemake.input[0]), sim["k"], sim["eps"], sim["delta"])
    write_text(snakemake.output.metrics, json.dumps(metrics, indent=1, sort_keys=True) + "\n")
    write_text(snakemake.output.tables, tables_markdown(metrics))


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
