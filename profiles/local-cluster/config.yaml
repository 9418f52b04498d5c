# Run every job as a separate, detached process through snakemake-executor-plugin-cluster-generic,
# as a batch scheduler would (tests/workflow/test_cluster.py runs room-tiny this way). Use it as the model
# of a profile for a scheduler without an executor plugin of its own: replace the three scripts
# with its submit, status and cancel commands (e.g. qsub / qstat / qdel).
executor: cluster-generic
cluster-generic-submit-cmd: profiles/local-cluster/submit.sh
cluster-generic-status-cmd: profiles/local-cluster/status.sh
cluster-generic-cancel-cmd: profiles/local-cluster/cancel.sh
jobs: 2
cores: 2                       # rules that ask for workflow.cores threads get 2
seconds-between-status-checks: 1
latency-wait: 5
