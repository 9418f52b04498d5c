"""Snakemake script of rule metrics: merge the stages' fragments into reports/<d>/metrics.json."""

import json

from landmarkdb import stage
from landmarkdb.artifacts import write_text
from landmarkdb.report.metrics import merge_fragments


def main(snakemake):
    merged = merge_fragments(snakemake.input)
    write_text(snakemake.output[0], json.dumps(merged, indent=1, sort_keys=True) + "\n")


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
