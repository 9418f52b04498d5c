"""Snakemake script of rule report_html: reports/<d>/index.html and its figures as PNG files."""

import json
from pathlib import Path

import pyarrow as pa
import pyarrow.csv as pcsv

from landmarkdb import stage
from landmarkdb.artifacts import atomic_path, read_parquet, write_text
from landmarkdb.dataset import read_poses
from landmarkdb.errors import InputError
from landmarkdb.logs import log
from landmarkdb.report import ReportData, build_report


def read_benchmarks(root: Path) -> dict[str, float]:
    """Every benchmark TSV under ``root`` -> its mean ``s`` (wall seconds) over repeats."""
    out = {}
    for path in sorted(root.rglob("*.tsv")):
        try:
            table = pcsv.read_csv(path, parse_options=pcsv.ParseOptions(delimiter="\t"))
        except pa.ArrowInvalid as exc:
            raise InputError(path, f"not a readable benchmark file ({exc})") from None
        if "s" not in table.column_names or table.num_rows == 0:
            raise InputError(path, "a benchmark file needs a column 's' and at least one row")
        seconds = table.column("s").to_pylist()
        out[path.relative_to(root).as_posix()] = sum(seconds) / len(seconds)
    return out


def main(snakemake):
    inp, out = snakemake.input, snakemake.output
    try:
        metrics = json.loads(Path(inp.metrics).read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise InputError(inp.metrics, f"not a readable JSON file ({exc})") from None
    data = ReportData(
        dataset=snakemake.wildcards.dataset,
        metrics=metrics,
        poses=read_poses(inp.poses),
        features=read_parquet(inp.features, ["image"]),
        fitted=read_parquet(inp.fitted),
        filter_stats=read_parquet(inp.filter_stats),
        visibility=read_parquet(inp.visibility, ["pose", "class"]),
        visibility_filtered=read_parquet(inp.filtered, ["pose", "class"]),
        regions={Path(p).stem: read_parquet(p) for p in inp.regions},
        benchmarks=read_benchmarks(Path(snakemake.params.benchmarks)),
        connectivity=snakemake.params.connectivity,
    )
    report = build_report(data)
    write_text(out.html, report.html)
    for path in out.figures:
        with atomic_path(path) as tmp:
            tmp.write_bytes(report.figures[Path(path).stem])
    log.info("report: %d sections' figures, %.1f MB of HTML", len(report.figures), len(report.html) / 1e6)


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
