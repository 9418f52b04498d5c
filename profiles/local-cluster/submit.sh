#!/usr/bin/env bash
# A stand-in for a batch scheduler's submit command (snakemake-executor-plugin-cluster-generic):
# copies the job script into a spool folder, starts it as a detached process in a session of its
# own (no tie to the submitting Snakemake: it survives it and shares no memory with it) and prints
# a job id for status.sh. Snakemake passes the job script as the last argument.
set -euo pipefail
jobscript="${*: -1}"
spool="${LANDMARKDB_SPOOL:-.snakemake/local-cluster}"
mkdir -p "$spool"
id="job$(date +%s%N)$RANDOM"
cp "$jobscript" "$spool/$id.sh"
setsid nohup bash -c 'echo $$ > "$1.pid"; bash "$1.sh" > "$1.out" 2>&1; echo $? > "$1.rc.tmp"; mv "$1.rc.tmp" "$1.rc"' \
    _ "$spool/$id" < /dev/null > /dev/null 2>&1 &
echo "$id"
