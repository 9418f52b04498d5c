#!/usr/bin/env bash
# Cancel command for submit.sh's jobs: stops each job's process group.
spool="${LANDMARKDB_SPOOL:-.snakemake/local-cluster}"
for id in "$@"; do
    [[ -f "$spool/$id.pid" ]] && kill -TERM -- "-$(cat "$spool/$id.pid")" 2> /dev/null
done
exit 0
