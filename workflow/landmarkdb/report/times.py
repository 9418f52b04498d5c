"""Stage times of a run: per-rule CPU, wall and memory from the benchmark files, the critical path
through the job DAG and the wall time predicted for N workers (``stage_times`` in metrics.json),
and the report section that shows them.

What is included: every job the metrics file depends on, i.e. every stage of the run. The
``metrics`` job itself and the report page (``report_html``) come after it and are not included
(each takes seconds); neither are the few small jobs without a benchmark file (metric merges, odometry),
which count as 0 s in the DAG. A benchmarked job whose file is missing is "not measured": it
counts as 0 s too, so the critical path and the predictions are then lower bounds, and the entry
says so.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from . import html as h
from .data import ReportData
from .inputs import Benchmark
from .jobgraph import JobGraph
from .schedule import critical_path, job_dag, predicted_wall
from .sections import times_block

Figures = dict[str, bytes]


def _stat(values: list[float | None]) -> tuple[float | None, float | None]:
    known = [v for v in values if v is not None]
    return (sum(known), max(known)) if known else (None, None)


def rule_table(graph: JobGraph, records: Mapping[str, Benchmark]) -> dict[str, dict]:
    """Per rule with a benchmark: jobs, measured jobs, wall and CPU seconds (sum and longest job),
    and the peak resident memory of its largest job (MB)."""
    rules: dict[str, list] = {}
    for job in graph.jobs:
        if job.benchmarked:
            rules.setdefault(job.rule, []).append(records.get(job.id))
    out = {}
    for rule, recs in rules.items():
        measured = [r for r in recs if r is not None]
        wall_sum, wall_max = _stat([r.wall_s for r in measured])
        cpu_sum, cpu_max = _stat([r.cpu_s for r in measured])
        out[rule] = {"jobs": len(recs), "measured": len(measured), "wall_s_sum": wall_sum,
                     "wall_s_max": wall_max, "cpu_s_sum": cpu_sum, "cpu_s_max": cpu_max,
                     "max_rss_mb": _stat([r.max_rss_mb for r in measured])[1]}
    return out


def stage_time_metrics(graph: JobGraph, records: Mapping[str, Benchmark], workers: Sequence[int]) -> dict:
    """The ``stage_times`` entry of metrics.json: per-rule times, the critical path and the wall
    time predicted for each number of workers (model: :mod:`landmarkdb.report.schedule`)."""
    seconds = {job.id: (records[job.id].wall_s if job.id in records else 0.0) for job in graph.jobs}
    cores = {j: max(1.0, r.cpu_s / r.wall_s) for j, r in records.items() if r.cpu_s and r.wall_s > 0}
    dag = job_dag(seconds, graph.edges, {j: c for j, c in cores.items() if j in seconds})
    path = critical_path(dag)
    missing = sorted(job.id for job in graph.jobs if job.benchmarked and job.id not in records)
    measured = [records[job.id] for job in graph.jobs if job.id in records]
    rule_of = {job.id: job.rule for job in graph.jobs}
    return {
        "jobs": len(graph.jobs),
        "benchmarked_jobs": sum(job.benchmarked for job in graph.jobs),
        "not_measured": missing,
        "wall_s_sum": sum(r.wall_s for r in measured),
        "cpu_s_sum": _stat([r.cpu_s for r in measured])[0],
        "rules": rule_table(graph, records),
        "critical_path": {"wall_s": path.seconds,
                          "jobs": [{"job": j, "rule": rule_of[j], "wall_s": seconds[j]} for j in path.jobs]},
        "predicted_wall_s": {str(n): predicted_wall(dag, n) for n in workers},
        "lower_bound": bool(missing),
    }


def times_section(data: ReportData) -> tuple[h.Section, Figures]:
    """Per-rule times, the critical path and the N-worker prediction (from metrics.json), above the
    table of every benchmark file's seconds."""
    block, figs = times_block(data.benchmarks)
    entry = data.metrics.get("stage_times")
    if not entry:
        note = h.note("metrics.json has no stage_times entry: no per-rule CPU, critical path or "
                      "prediction (measured job times only).")
        return h.Section("times", "Stage times", note + block), figs
    return h.Section("times", "Stage times", _summary(entry) + block), figs


def _summary(entry: dict) -> str:
    rules = [[rule, r["jobs"], r["measured"], r["wall_s_sum"], r["wall_s_max"], r["cpu_s_sum"], r["cpu_s_max"],
              r["max_rss_mb"]] for rule, r in entry["rules"].items()]
    rules.sort(key=lambda row: -(row[5] or 0))
    cp = entry["critical_path"]
    path, elapsed = [], 0.0
    for step in cp["jobs"]:
        elapsed += step["wall_s"]
        path.append([step["job"], step["rule"], step["wall_s"], elapsed])
    one = entry["predicted_wall_s"].get("1")
    pred = sorted([int(n), s, (one / s if one and s else None)] for n, s in entry["predicted_wall_s"].items())
    parts = [h.paragraph(
        f"{entry['benchmarked_jobs']} benchmarked jobs of {entry['jobs']} in the job DAG of this run "
        "(Snakemake's own DAG of every stage up to metrics.json; the metrics and report jobs come after "
        "it and are not included). Wall and CPU seconds are Snakemake's s and cpu_time columns "
        "(CPU: user + system time of the job's processes, so a threaded job's CPU exceeds its wall "
        "time), memory its max_rss. "
        f"Summed: {h.fmt(entry['wall_s_sum'])} s wall, {h.fmt(entry['cpu_s_sum'])} s CPU.")]
    if entry["not_measured"]:
        parts.append(h.note(f"Not measured (no benchmark file): {', '.join(entry['not_measured'])}. "
                            "They count as 0 s: the critical path and the predictions are lower bounds."))
    parts.append(h.table(["rule", "jobs", "measured", "wall s (sum)", "wall s (longest job)", "CPU s (sum)",
                          "CPU s (largest job)", "peak memory (MB)"], rules,
                         caption="Per rule, by CPU seconds"))
    parts.append(h.row(
        h.table(["job on the critical path", "rule", "wall s", "elapsed s"], path,
                caption=f"Critical path: {h.fmt(cp['wall_s'])} s, the wall time no number of workers can beat"),
        h.table(["workers", "predicted wall s", "speed-up over 1 worker"], pred,
                caption="Predicted wall time for N workers")))
    parts.append(h.paragraph(
        "Prediction model: each job runs for its measured wall time and holds as many of the N "
        "workers (cores) as it kept busy on average (CPU ÷ wall seconds, at least 1, at most N); a "
        "job starts when its inputs are done and enough workers are free, the ready job with the "
        "longest chain of work after it first (list scheduling on Snakemake's DAG). It leaves out "
        "scheduler overhead and contention between concurrent jobs, so a real run is somewhat "
        "slower; and a job given more threads on a larger machine may be faster than measured."))
    return "".join(parts)
