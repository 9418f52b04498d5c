# SLURM profile (snakemake-executor-plugin-slurm; `pip install -e '.[cluster]'`):
#   snakemake --profile profiles/slurm --config dataset=<name>
# Every rule gets threads, memory (MB) and a time limit (minutes) from its measured benchmark TSVs
# on `room` (data/room/benchmarks/, 1200 images, 2-core VM): memory is about twice the measured
# peak RSS, the time limit at least ten times the measured wall time (at least 10 min), so a
# dataset several times larger still fits. Scale them for a bigger dataset: the classes matching
# and the COLMAP mappers grow with the number of image pairs, the rest with the number of images.
# Set your account and partition below (or with --slurm-... options / SBATCH defaults).
executor: slurm
jobs: 64
cores: 64                      # cap on threads of one job (rules ask for workflow.cores)
latency-wait: 60               # shared file systems show new files late
retries: 1
default-resources:
  mem_mb: 1000
  runtime: 10
  # slurm_account: mylab
  # slurm_partition: cpu
set-threads:
  render_dataset: 8            # 78 s CPU on 2 threads for room: parallel over images
  poses_pairs: 4               # 8.7 s CPU (pair motion on a thread pool)
  render_queries: 8
  render_trajectory: 8
set-resources:
  render_dataset: {mem_mb: 2000, runtime: 20}        # room: 70 s, 0.56 GB
  features_chunk: {mem_mb: 1000, runtime: 10}        # room: 10 s per chunk of 150 images, 0.31 GB
  features_gather: {mem_mb: 1500, runtime: 10}       # 2.8 s, 0.43 GB
  classes_match: {mem_mb: 3000, runtime: 10}         # 16 s per block, 1.24 GB
  classes_gather: {mem_mb: 2000, runtime: 10}        # 6 s, 0.91 GB
  classes_truth: {mem_mb: 5000, runtime: 10}         # 13 s, 2.5 GB
  filter_visibility: {mem_mb: 1000, runtime: 10}     # 1.5 s, 0.26 GB
  poses_pairs: {mem_mb: 2000, runtime: 10}           # 38 s, 0.97 GB
  poses_ours: {mem_mb: 1000, runtime: 10}            # 26 s, 0.40 GB
  poses_colmap_database: {mem_mb: 1000, runtime: 30} # all components: 52 s CPU (441 s wall at load ~25), 0.39 GB
  poses_colmap_map: {mem_mb: 1000, runtime: 60}      # one component of 300 images: see README (COLMAP cross-check)
  poses_colmap_merge: {mem_mb: 1000, runtime: 10}
  poses_refine: {mem_mb: 2000, runtime: 20}         # room: 20 s CPU
  poses_gather: {mem_mb: 1000, runtime: 10}
  decompose: {mem_mb: 1000, runtime: 10}             # 2-26 s per setting, 0.39 GB
  landmarks: {mem_mb: 1500, runtime: 10}
  # localize and tracking: measured on room while the 2-core machine ran ~30 other jobs (wall
  # times 5-10x an idle run's), so these limits are generous
  render_queries: {mem_mb: 2000, runtime: 30}        # 1,500 query images: 395 s under load
  query_features: {mem_mb: 1500, runtime: 30}        # 333 s under load
  points: {mem_mb: 2000, runtime: 20}                # 56 s under load
  points_truth: {mem_mb: 5000, runtime: 30}          # 272 s under load
  localize_members: {mem_mb: 2000, runtime: 20}
  localize_full: {mem_mb: 4000, runtime: 120}
  localize_setting: {mem_mb: 3000, runtime: 120}     # 200 queries x 5 databases: ~6 min under load
  localize_metrics: {mem_mb: 1000, runtime: 10}
  render_trajectory: {mem_mb: 2000, runtime: 60}     # 300 frames x 4 images: 17 min under load
  trajectory_features: {mem_mb: 1500, runtime: 30}
  tracking_database: {mem_mb: 3000, runtime: 60}
  tracking_odometry: {mem_mb: 1000, runtime: 10}
  tracking_metrics: {mem_mb: 1000, runtime: 10}
  metrics: {mem_mb: 500, runtime: 10}
  report_html: {mem_mb: 2000, runtime: 10}
  simulate_worlds: {mem_mb: 2000, runtime: 30}
  simulate_decompose: {mem_mb: 2000, runtime: 60}
  simulate_optimum: {mem_mb: 4000, runtime: 60}
