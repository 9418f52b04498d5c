"""The job DAG of a run as Snakemake builds it: every job with its rule, its benchmark file (if the
rule declares one) and the jobs it waits for.

Snakemake is the only source that resolves input functions, wildcards and every rule's declared
inputs and outputs, so the graph is taken from its own DAG (through its Python API, as
``snakemake --forceall --dag`` would build it, without a lock and without running anything) rather
than rebuilt from a copy of the rules' structure that would drift from them. The command-line
exports (``--dag``, ``--d3dag``) name jobs by rule and wildcards only, not by benchmark file, hence
the API.
"""

from __future__ import annotations

import asyncio
import io
import os
from collections.abc import Iterable, Mapping
from contextlib import redirect_stdout
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Job:
    """One job: its id in the graph (the benchmark file relative to ``benchmarks`` when it has one,
    else rule and wildcards), its rule, and whether it writes a benchmark file there."""

    id: str
    rule: str
    benchmarked: bool


@dataclass(frozen=True)
class JobGraph:
    jobs: tuple[Job, ...]
    edges: tuple[tuple[str, str], ...]  # (job, a job that waits for it)


def _job_id(job, benchmarks: Path) -> tuple[str, bool]:
    if job.benchmark is not None:
        path = Path(str(job.benchmark))
        if path.is_relative_to(benchmarks):
            return path.relative_to(benchmarks).as_posix(), True
    wildcards = ",".join(f"{k}={v}" for k, v in sorted(job.wildcards_dict.items()))
    return f"{job.rule.name}[{wildcards}]", False


def snakemake_job_graph(snakefile: str | os.PathLike, config: Mapping, targets: Iterable[str],
                        benchmarks: str | os.PathLike, workdir: str | os.PathLike = ".") -> JobGraph:
    """All jobs needed for ``targets`` under ``config`` (as if every output were missing), named by
    their benchmark file under ``benchmarks`` (a path relative to ``workdir``)."""
    from snakemake.api import SnakemakeApi
    from snakemake.settings.enums import Quietness
    from snakemake.settings.types import (
        ConfigSettings,
        DAGSettings,
        OutputSettings,
        ResourceSettings,
    )

    benchmarks = Path(benchmarks)
    output = OutputSettings(quiet={Quietness.ALL}, enable_file_logging=False)
    with SnakemakeApi(output) as api, redirect_stdout(io.StringIO()):
        workflow_api = api.workflow(
            resource_settings=ResourceSettings(cores=1, nodes=1),
            config_settings=ConfigSettings(config=dict(config), replace_workflow_config=True),
            snakefile=Path(snakefile).resolve(), workdir=Path(workdir).resolve())
        dag_api = workflow_api.dag(DAGSettings(targets=frozenset(targets), forceall=True))
        dag_api.printd3dag()  # builds the DAG without a lock or running anything (output discarded)
        dag = workflow_api._workflow.dag
        # As if every output were missing, a checkpoint counts as not yet run, so the jobs that
        # depend on its outputs are unknown; the checkpoints of a finished run have their outputs
        # on disk, and Snakemake adds those jobs as it does after a checkpoint finishes.
        checkpoints = [job for job in dag.jobs if job.is_checkpoint
                       and all(Path(str(f)).exists() for f in job.output)]
        if checkpoints:
            asyncio.run(dag.update_checkpoint_dependencies(checkpoints))
        names = {job: _job_id(job, benchmarks) for job in dag.jobs}
        edges = sorted({(names[dep][0], names[job][0]) for job in dag.jobs for dep in dag.dependencies[job]})
    jobs = sorted((Job(name, job.rule.name, bench) for job, (name, bench) in names.items()), key=lambda j: j.id)
    return JobGraph(tuple(jobs), tuple(edges))
