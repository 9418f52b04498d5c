#!/usr/bin/env bash
# Status command for submit.sh's jobs: prints success, failed or running, as
# snakemake-executor-plugin-cluster-generic expects. A job whose process is gone without leaving
# an exit status (killed) has failed.
spool="${LANDMARKDB_SPOOL:-.snakemake/local-cluster}"
job="$spool/$1"
alive() { [[ ! -f "$job.pid" ]] || kill -0 "$(cat "$job.pid")" 2> /dev/null; }
if [[ ! -f "$job.rc" ]] && ! alive; then
    sleep 1  # it may have finished between the two checks
fi
if [[ -f "$job.rc" ]]; then
    [[ "$(cat "$job.rc")" == 0 ]] && echo success || echo failed
elif alive; then
    echo running
else
    echo failed
fi
