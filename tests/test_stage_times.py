"""Stage times: critical path and N-worker prediction on small DAGs, the metrics entry built from
benchmark records and a job graph, and the report section on room-tiny."""

from __future__ import annotations

import json

import pyarrow as pa
import pytest
from landmarkdb.report.data import ReportData
from landmarkdb.report.inputs import Benchmark, read_benchmark_records
from landmarkdb.report.jobgraph import Job, JobGraph
from landmarkdb.report.schedule import (
    critical_path,
    job_dag,
    predicted_wall,
    remaining_time,
)
from landmarkdb.report.times import stage_time_metrics, times_section

# a -> b -> d and a -> c -> d: a fork of a long (b) and a short (c) branch, plus an independent e.
SECONDS = {"a": 2.0, "b": 5.0, "c": 1.0, "d": 3.0, "e": 4.0}
EDGES = [("a", "b"), ("a", "c"), ("b", "d"), ("c", "d")]


def test_critical_path_is_the_heaviest_chain():
    path = critical_path(job_dag(SECONDS, EDGES))
    assert path.jobs == ("a", "b", "d") and path.seconds == 10.0
    assert critical_path(job_dag({}, [])).seconds == 0.0


def test_remaining_time_counts_the_job_and_its_longest_tail():
    assert remaining_time(job_dag(SECONDS, EDGES)) == {"a": 10.0, "b": 8.0, "c": 4.0, "d": 3.0, "e": 4.0}


def test_one_worker_runs_everything_in_turn_and_many_reach_the_critical_path():
    dag = job_dag(SECONDS, EDGES)
    assert predicted_wall(dag, 1) == sum(SECONDS.values())
    assert predicted_wall(dag, 32) == 10.0


def test_two_workers_follow_critical_path_priority():
    # t=0: a (level 10) and e (4) start; t=2: b, c ready, b (8) takes the free worker;
    # t=4: e ends, c starts; t=5: c ends; t=7: b ends, d starts; t=10.
    assert predicted_wall(job_dag(SECONDS, EDGES), 2) == 10.0
    # three independent jobs 3, 3, 2 on two workers: 3 | 3 then 2 -> 5
    assert predicted_wall(job_dag({"x": 3.0, "y": 3.0, "z": 2.0}, []), 2) == 5.0


def test_a_multicore_job_holds_its_workers():
    seconds = {"big": 4.0, "s1": 4.0, "s2": 2.0}
    assert predicted_wall(job_dag(seconds, []), 2) == 6.0  # big | s1, then s2 beside the first to end
    # big keeps both workers busy for its 4 s; s1 and s2 then run side by side
    assert predicted_wall(job_dag(seconds, [], {"big": 2.0}), 2) == 8.0
    assert predicted_wall(job_dag(seconds, [], {"big": 2.0}), 4) == 4.0
    assert predicted_wall(job_dag(seconds, [], {"big": 8.0}), 2) == 8.0  # capped at the machine


def test_bad_job_graphs_are_refused():
    with pytest.raises(ValueError, match="cycle"):
        job_dag({"a": 1.0, "b": 1.0}, [("a", "b"), ("b", "a")])
    with pytest.raises(ValueError, match="without a time: 'z'"):
        job_dag({"a": 1.0}, [("a", "z")])
    with pytest.raises(ValueError, match="cores >= 1"):
        job_dag({"a": 1.0}, [], {"a": 0.5})
    with pytest.raises(ValueError, match="workers"):
        predicted_wall(job_dag({"a": 1.0}, []), 0)


def _graph() -> JobGraph:
    jobs = (Job("render.tsv", "render_dataset", True), Job("features/chunk_0.tsv", "features_chunk", True),
            Job("features/chunk_1.tsv", "features_chunk", True), Job("features/gather.tsv", "features_gather", True),
            Job("metrics[dataset=x]", "metrics", False))
    edges = (("render.tsv", "features/chunk_0.tsv"), ("render.tsv", "features/chunk_1.tsv"),
             ("features/chunk_0.tsv", "features/gather.tsv"), ("features/chunk_1.tsv", "features/gather.tsv"),
             ("features/gather.tsv", "metrics[dataset=x]"))
    return JobGraph(jobs, edges)


def test_metrics_entry_per_rule_and_path():
    records = {"render.tsv": Benchmark(10.0, 20.0, 500.0), "features/chunk_0.tsv": Benchmark(4.0, 4.0, 300.0),
               "features/chunk_1.tsv": Benchmark(6.0, 5.0, 320.0), "features/gather.tsv": Benchmark(1.0, 1.0, 400.0),
               "stale/other.tsv": Benchmark(99.0, 99.0, 1.0)}  # a file of no job in the graph: ignored
    m = stage_time_metrics(_graph(), records, [1, 2])
    assert m["rules"]["features_chunk"] == {"jobs": 2, "measured": 2, "wall_s_sum": 10.0, "wall_s_max": 6.0,
                                            "cpu_s_sum": 9.0, "cpu_s_max": 5.0, "max_rss_mb": 320.0}
    assert m["wall_s_sum"] == 21.0 and m["cpu_s_sum"] == 30.0 and not m["lower_bound"]
    assert [j["job"] for j in m["critical_path"]["jobs"]][:3] == ["render.tsv", "features/chunk_1.tsv",
                                                                   "features/gather.tsv"]
    assert m["critical_path"]["wall_s"] == 17.0
    assert m["predicted_wall_s"] == {"1": 21.0, "2": 17.0}
    json.dumps(m)  # the entry goes into metrics.json


def test_missing_benchmarks_are_named_and_make_a_lower_bound():
    records = {"render.tsv": Benchmark(10.0, None, None), "features/chunk_0.tsv": Benchmark(4.0, 4.0, 300.0)}
    m = stage_time_metrics(_graph(), records, [2])
    assert m["not_measured"] == ["features/chunk_1.tsv", "features/gather.tsv"] and m["lower_bound"]
    assert m["rules"]["features_gather"]["measured"] == 0 and m["rules"]["features_gather"]["wall_s_sum"] is None
    assert m["rules"]["render_dataset"]["cpu_s_sum"] is None
    assert m["critical_path"]["wall_s"] == 14.0


def test_section_names_what_was_not_measured():
    records = {"render.tsv": Benchmark(10.0, 12.0, 500.0), "features/chunk_0.tsv": Benchmark(4.0, 4.0, 300.0)}
    metrics = {"stage_times": stage_time_metrics(_graph(), records, [1, 2, 32])}
    benchmarks = {path: r.wall_s for path, r in records.items()}
    section, figs = times_section(ReportData("x", metrics, pa.table({"image": ["a.png"]}), benchmarks=benchmarks))
    assert "Not measured (no benchmark file): features/chunk_1.tsv, features/gather.tsv" in section.body
    assert "lower bounds" in section.body and "Critical path: 14" in section.body
    assert set(figs) == {"stage_times"}
    bare, _ = times_section(ReportData("x", {}, pa.table({"image": ["a.png"]}), benchmarks=benchmarks))
    assert "no stage_times entry" in bare.body and "Critical path" not in bare.body


def test_benchmark_records_are_read_with_missing_values(tmp_path):
    (tmp_path / "features").mkdir()
    header = "s\th:m:s\tmax_rss\tmax_vms\tmax_uss\tmax_pss\tio_in\tio_out\tmean_load\tcpu_time\n"
    (tmp_path / "features" / "chunk_0.tsv").write_text(header + "9.5\t0:00:09\t291.9\t1\t1\t1\t1\t1\t90\t9.07\n")
    (tmp_path / "render.tsv").write_text(header + "2.0\t0:00:02\t-\t-\t-\t-\t-\t-\t-\t-\n")
    records = read_benchmark_records(tmp_path)
    assert records["features/chunk_0.tsv"] == Benchmark(9.5, 9.07, 291.9)
    assert records["render.tsv"] == Benchmark(2.0, None, None)


@pytest.mark.slow
def test_stage_times_of_tiny_run(tiny_run):
    """metrics.json's stage_times covers every benchmark file of the run through Snakemake's DAG,
    and the report page shows its tables."""
    root = tiny_run / "data" / "room-tiny" / "benchmarks"
    files = set(read_benchmark_records(root))
    m = json.loads((tiny_run / "reports" / "room-tiny" / "metrics.json").read_text())["stage_times"]
    assert m["not_measured"] == [] and m["benchmarked_jobs"] == len(files)
    assert sum(r["jobs"] for r in m["rules"].values()) == len(files)
    path = [j["job"] for j in m["critical_path"]["jobs"]]
    assert path[0] == "render.tsv" and "features/gather.tsv" in path
    assert m["predicted_wall_s"]["32"] == pytest.approx(m["critical_path"]["wall_s"])
    assert m["predicted_wall_s"]["1"] >= m["predicted_wall_s"]["2"] >= m["predicted_wall_s"]["32"]
    html = (tiny_run / "reports" / "room-tiny" / "index.html").read_text()
    assert "Critical path" in html and "Predicted wall time for N workers" in html
