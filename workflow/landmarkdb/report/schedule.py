"""Wall time of a job DAG from measured job times: the critical path and a list-scheduling
prediction for N workers.

The model: every job takes its measured wall time, independent of what runs beside it, and holds
``cores`` of the N workers meanwhile (its measured mean parallelism, CPU / wall seconds, at least 1
and at most N; a worker is a core); a job starts as soon as all its dependencies have finished and
enough workers are free. Ready jobs are started in the order of their remaining path to the end of
the DAG, longest first (critical-path list scheduling, "HLFET"), each that fits, ties broken by job
name so that the prediction is deterministic. With one-core jobs the prediction is the sum of the
job times on one worker, the critical path on unboundedly many, and in between within a factor
2 - 1/N of the best possible schedule (Graham's bound). It leaves out what it cannot see: the
scheduler's overhead between jobs, contention of concurrent jobs for memory bandwidth and disk, and
that a job given more threads on a larger machine might run faster than measured.
"""

from __future__ import annotations

import heapq
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import networkx as nx

_END = object()  # the sink that every job leads to in the longest-path graph


@dataclass(frozen=True)
class CriticalPath:
    """The longest chain of dependent jobs and its total time (seconds)."""

    jobs: tuple[str, ...]
    seconds: float


def job_dag(seconds: Mapping[str, float], edges: Iterable[tuple[str, str]],
            cores: Mapping[str, float] | None = None) -> nx.DiGraph:
    """The DAG of the jobs in ``seconds`` (job -> wall seconds, >= 0) with edges (before, after);
    ``cores``: the workers each job holds while it runs (>= 1; 1 for a job not listed).

    Raises ValueError for an edge naming an unknown job, a negative time or cores, or a cycle."""
    dag = nx.DiGraph()
    cores = cores or {}
    for job, s in seconds.items():
        c = cores.get(job, 1.0)
        if not s >= 0 or not c >= 1:
            raise ValueError(f"job {job!r}: needs time >= 0 s and cores >= 1, got {s} s, {c} cores")
        dag.add_node(job, seconds=float(s), cores=float(c))
    for before, after in edges:
        for job in (before, after):
            if job not in seconds:
                raise ValueError(f"edge ({before!r}, {after!r}) names a job without a time: {job!r}")
        dag.add_edge(before, after)
    if not nx.is_directed_acyclic_graph(dag):
        raise ValueError(f"the job graph has a cycle: {nx.find_cycle(dag)}")
    return dag


def critical_path(dag: nx.DiGraph) -> CriticalPath:
    """The chain of dependent jobs with the largest sum of job times (the wall time no number of
    workers can beat). Each edge carries the time of the job it leaves, and every job has an edge
    to a common sink, so networkx's longest path is the heaviest chain of jobs."""
    if dag.number_of_nodes() == 0:
        return CriticalPath((), 0.0)
    g = nx.DiGraph()
    g.add_weighted_edges_from((u, v, dag.nodes[u]["seconds"]) for u, v in dag.edges)
    g.add_weighted_edges_from((u, _END, s) for u, s in dag.nodes(data="seconds"))
    path = [job for job in nx.dag_longest_path(g, weight="weight", topo_order=_topological(g))
            if job is not _END]
    return CriticalPath(tuple(path), float(sum(dag.nodes[j]["seconds"] for j in path)))


def _topological(g: nx.DiGraph) -> list:
    """A topological order that does not depend on insertion order (jobs sorted by name)."""
    return list(nx.lexicographical_topological_sort(g, key=lambda n: "" if n is _END else f"~{n}"))


def remaining_time(dag: nx.DiGraph) -> dict[str, float]:
    """Each job's time plus the longest chain of jobs after it (its "bottom level")."""
    level: dict[str, float] = {}
    for job in reversed(list(nx.topological_sort(dag))):
        after = max((level[s] for s in dag.successors(job)), default=0.0)
        level[job] = dag.nodes[job]["seconds"] + after
    return level


def predicted_wall(dag: nx.DiGraph, workers: int) -> float:
    """Wall seconds of the DAG on ``workers`` identical workers under the model of this module."""
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    level = remaining_time(dag)
    need = {job: min(float(c), float(workers)) for job, c in dag.nodes(data="cores")}
    waiting = {job: dag.in_degree(job) for job in dag}
    ready = sorted((j for j, n in waiting.items() if n == 0), key=lambda j: (-level[j], j))
    running: list[tuple[float, str]] = []  # heap of (finish time, job)
    free, now = float(workers), 0.0
    while ready or running:
        for job in [j for j in ready]:
            if need[job] <= free + 1e-9:
                ready.remove(job)
                free -= need[job]
                heapq.heappush(running, (now + dag.nodes[job]["seconds"], job))
        now, done = heapq.heappop(running)
        finished = [done]
        while running and running[0][0] == now:  # jobs ending at the same instant free together
            finished.append(heapq.heappop(running)[1])
        for job in finished:
            free += need[job]
            for after in dag.successors(job):
                waiting[after] -= 1
                if waiting[after] == 0:
                    ready.append(after)
        ready.sort(key=lambda j: (-level[j], j))
    return now
