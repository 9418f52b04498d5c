"""Readers of the report's inputs that are not Parquet artifacts: benchmark TSVs (JSON metrics:
``artifacts.read_json``)."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import pyarrow as pa
import pyarrow.csv as pcsv

from ..errors import InputError


def read_benchmarks(root: str | os.PathLike) -> dict[str, float]:
    """Every Snakemake benchmark TSV under ``root`` (path relative to it) -> its mean ``s``
    (wall seconds) over repeats; no folder means no benchmarks."""
    root = Path(root)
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


@dataclass(frozen=True)
class Benchmark:
    """One job's benchmark file, averaged over its repeats: wall and CPU seconds (Snakemake's ``s``
    and ``cpu_time``: user + system time of the job's process tree) and peak resident memory
    (``max_rss``, MB; None where psutil could not measure them)."""

    wall_s: float
    cpu_s: float | None
    max_rss_mb: float | None


def _mean(table: pa.Table, column: str) -> float | None:
    if column not in table.column_names:
        return None
    values = [v for v in table.column(column).to_pylist() if isinstance(v, (int, float))]
    return sum(values) / len(values) if values else None


def read_benchmark_records(root: str | os.PathLike) -> dict[str, Benchmark]:
    """Every Snakemake benchmark TSV under ``root`` (path relative to it) -> its :class:`Benchmark`;
    no folder means no benchmarks. A file without a wall time is an InputError naming it."""
    root = Path(root)
    out = {}
    for path in sorted(root.rglob("*.tsv")):
        try:
            table = pcsv.read_csv(path, parse_options=pcsv.ParseOptions(delimiter="\t"),
                                  convert_options=pcsv.ConvertOptions(null_values=["-", "NA", ""]))
        except pa.ArrowInvalid as exc:
            raise InputError(path, f"not a readable benchmark file ({exc})") from None
        wall = _mean(table, "s")
        if wall is None:
            raise InputError(path, "a benchmark file needs a column 's' and at least one row")
        out[path.relative_to(root).as_posix()] = Benchmark(wall, _mean(table, "cpu_time"), _mean(table, "max_rss"))
    return out
