# landmarkdb pipeline configuration. Every parameter is validated against
# workflow/schemas/config.schema.yaml before anything runs.

# Dataset to process: the folder data/<dataset>/. A name listed under render.presets is rendered
# by the pipeline (synthetic room with ground truth); any other name must be a folder in the
# dataset format (images/, poses.csv, camera.yaml; see README). Switch with --config dataset=NAME.
dataset: room

# --- Stage "render": synthetic datasets with ground truth ------------------------------------
render:
  presets:
    # The thesis's lab room: a 6 m x 3 m sampling area at 25 cm (25 x 12 poses), 4 headings each.
    room:
      seed: 7                 # seed of textures, obstacle-free jitter and exposure (integer)
      room_size: [9.0, 6.0, 2.6]   # room interior x, y extent and ceiling height (m)
      grid:
        shape: [25, 12]       # poses along x (grid_i) and y (grid_j)
        spacing: 0.25         # grid spacing (m)
        origin: [1.5, 1.6]    # position of pose grid_i = grid_j = 0 (m)
      headings_deg: [0, 90, 180, 270]  # nominal yaw of the images at each pose (deg, from +x towards +y)
      camera:
        width: 640            # image width (px)
        height: 480           # image height (px)
        hfov_deg: 60.0        # horizontal field of view (deg)
        height_m: 1.0         # nominal camera height above the floor (m)
      jitter:
        position_m: 0.02      # std. dev. of the true camera position around the nominal one, per axis (m)
        yaw_deg: 1.0          # std. dev. of the true yaw around the nominal heading (deg)
        tilt_deg: 0.3         # std. dev. of the true pitch and roll (deg)
      exposure:
        gain_sigma: 0.05      # std. dev. of the per-image exposure gain around 1 (fraction)
        noise_sigma: 1.0      # std. dev. of additive sensor noise (grey levels of 255)
      obstacles:              # occluding boxes: [x_min, y_min, x_max, y_max, height] (m)
        - [2.6, 4.75, 3.6, 5.35, 0.8]
        - [7.85, 0.55, 8.45, 1.65, 1.4]
      textures:
        texels_per_m: 400     # texture resolution on every surface (texels per metre)
        posters: 19           # distinct posters; with the copies they fill the 1.15 m wall slots
        repeated_posters: 3   # of those, how many appear twice (same wall or another wall)
        floor_tile_m: 0.6     # side of the repeated floor tile (m)
      supersampling: 3        # rays per pixel along each image axis (anti-aliasing)
    # A few poses at low resolution, for tests and quick checks.
    room-tiny:
      seed: 3
      room_size: [6.0, 4.0, 2.6]
      grid:
        shape: [4, 3]
        spacing: 0.25
        origin: [2.0, 1.5]
      headings_deg: [0, 90, 180, 270]
      camera:
        width: 320
        height: 240
        hfov_deg: 60.0
        height_m: 1.0
      jitter:
        position_m: 0.02
        yaw_deg: 1.0
        tilt_deg: 0.3
      exposure:
        gain_sigma: 0.05
        noise_sigma: 1.0
      obstacles:
        - [3.6, 2.9, 4.2, 3.3, 0.8]
      textures:
        texels_per_m: 200
        posters: 8
        repeated_posters: 2
        floor_tile_m: 0.6
      supersampling: 2
    # The thesis's room at 4x its sampling area, for benchmarks/scale.py (not in the default run):
    # a 12 m x 6 m area at 25 cm (48 x 24 poses), 4 headings each = 4,608 images; the walls, posters
    # and boxes grow with it so that a pose sees a scene like room's (--config dataset=room-large).
    room-large:
      seed: 11
      room_size: [14.75, 9.0, 2.6]
      grid:
        shape: [48, 24]
        spacing: 0.25
        origin: [1.5, 1.6]
      headings_deg: [0, 90, 180, 270]
      camera:
        width: 640
        height: 480
        hfov_deg: 60.0
        height_m: 1.0
      jitter:
        position_m: 0.02
        yaw_deg: 1.0
        tilt_deg: 0.3
      exposure:
        gain_sigma: 0.05
        noise_sigma: 1.0
      obstacles:
        - [2.6, 7.75, 3.6, 8.35, 0.8]
        - [9.6, 7.7, 10.8, 8.4, 1.1]
        - [6.0, 0.3, 7.2, 1.3, 1.0]
        - [13.6, 0.55, 14.2, 1.65, 1.4]
      textures:
        texels_per_m: 400
        posters: 33           # the walls' 38 slots of 1.15 m, as room's 22 are: 33 + 5 copies
        repeated_posters: 5
        floor_tile_m: 0.6
      supersampling: 3
    # A second room of room's scale for results on a scene nothing was tuned on (not in the default
    # run; --config dataset=room-b): another size, ceiling, texture seed, poster count, floor tile,
    # three other boxes and another grid (18 x 13 poses at 30 cm), 4 headings each = 936 images.
    room-b:
      seed: 23
      room_size: [8.0, 7.0, 2.8]
      grid:
        shape: [18, 13]
        spacing: 0.3
        origin: [1.35, 1.6]
      headings_deg: [0, 90, 180, 270]
      camera:
        width: 640
        height: 480
        hfov_deg: 60.0
        height_m: 1.0
      jitter:
        position_m: 0.02
        yaw_deg: 1.0
        tilt_deg: 0.3
      exposure:
        gain_sigma: 0.05
        noise_sigma: 1.0
      obstacles:
        - [5.0, 5.6, 5.8, 6.4, 1.0]
        - [1.2, 0.3, 2.0, 1.1, 0.7]
        - [6.9, 2.5, 7.6, 3.4, 1.6]
      textures:
        texels_per_m: 400
        posters: 18           # the walls' 22 slots: 18 + 4 copies
        repeated_posters: 4
        floor_tile_m: 0.5
      supersampling: 3

# --- Stage "features": SIFT keypoints and descriptors (OpenCV) -------------------------------
features:
  chunks: 8                   # image chunks processed as separate jobs (parallelism; >= 1)
  sift:
    nfeatures: 0              # keep the best N keypoints per image (0 = all)
    n_octave_layers: 3        # scale levels per octave (Lowe: 3)
    contrast_threshold: 0.04  # DoG contrast threshold (OpenCV default 0.04)
    edge_threshold: 10.0      # principal-curvature ratio threshold (Lowe: 10)
    sigma: 1.6                # Gaussian blur of the first octave (px)

# --- Pose graph G of a dataset (SPEC §0): grid neighbours of poses.csv's grid_i, grid_j, or a graph
# built from the poses' positions for captures without grid indices (landmarkdb/pose_graph.py) ----
pose_graph:
  graph: auto                 # auto: the grid when poses.csv gives grid indices (or snap_spacing is set),
                              # else rng; grid: always the grid (needs grid indices or snap_spacing);
                              # rng: relative neighbourhood graph of the positions (connected; on a
                              # square grid exactly its 4-connected grid); knn: each pose to its knn
                              # nearest; radius: poses within radius x the median neighbour spacing
  connectivity: 4             # grid graph: adjacent cells 4 (sides) or 8 (sides and diagonals); thesis: unclear, 4
  snap_spacing: null          # for a poses.csv without grid_i, grid_j: null joins the poses by position
                              # (graph above); a number rounds each pose's x, y to a grid of this spacing
                              # with origin at the minimum x, y (m; two poses in one cell stop the run).
                              # Ignored when poses.csv gives grid indices.
  knn: 4                      # graph knn: neighbours per pose (the graph is their symmetric union)
  radius: 1.5                 # graph radius: join poses within this multiple of the median neighbour spacing
  max_grid_offset: 0.5        # when poses.csv gives grid indices: a pose's x, y may lie at most this many grid
                              # spacings from its cell's nominal position (an affine grid fitted to all
                              # poses); farther stops the run naming the line. null: no check
  scale_counts: true          # a position graph (a capture without grid indices) of n poses: filter.min_poses
                              # and regions.delta, set on the thesis's 300-pose grid, become the same
                              # shares of n (16 n / 300 rounded up, at least a pose's neighbourhood;
                              # 3 n / 300 rounded down; never above the values here), stated in
                              # filter.log, the regions logs and the report (landmarkdb/capture_scale.py;
                              # chosen on shared/real's two captures). Grids (every preset) keep the
                              # thesis's values; false: the values here everywhere

# --- Stage "classes": feature equivalence classes (thesis Algorithm 6.3, SPEC §3.8) -------------
# A pose's image features are the union over its images. Features of poses at most eps hops
# apart are related to their nearest neighbour when the descriptor distance is <= tau; mutual
# matches join classes (transitive closure); a class with a one-way match or with two features
# of one pose is excluded as ambiguous. The pose graph is the grid of pose_graph.connectivity.
classes:
  eps: 5                      # compare poses up to this pose-graph distance (hops; thesis: 5)
  tau: 250                    # max. L2 distance of a match between uint8 SIFT descriptors (norm ~512);
                              # ~0.49 x norm: beyond it most mutual nearest neighbours are wrong
                              # (benchmarks/classes_tau.py on room)
  blocks: 4                   # blocks of pose pairs matched as separate jobs (parallelism; >= 1)
  geometry:                   # our addition to Alg. 6.3 (landmarkdb/classes/geometry.py): a retained class
                              # must be one scene point under the nominal poses of poses.csv (level
                              # cameras at one height); otherwise it is excluded as inconsistent_geometry
    max_ray_residual_deg: 3.0 # largest angle between a member's viewing ray and the triangulated point
                              # (deg; ~3x the nominal heading error; 0 switches the check off)
    max_size_ratio: 1.5       # largest ratio of two members' metric keypoint sizes (size x depth / fx)
    max_excluded_fraction: 0.25  # the check switches itself off, with a warning in the log and the
                              # report, where it would exclude more than this fraction of the retained
                              # keypoints: the cameras are then not level at one height (room: 0.05)
  truth:                      # scoring against the rendered ground truth (presets only)
    tolerance_m: 0.02         # two keypoints are one scene feature if their 3-D points are this close (m)
    tolerance_rel: 0.15       # ... or closer than this fraction of their mean metric keypoint size
    scale_ratio: 1.5          # ... and their metric keypoint sizes agree within this factor
    angle_deg: 30.0           # ... and their keypoint orientations within this angle (deg)

# --- Stage "poses": where every image was taken, from the images alone (thesis §6.1, SPEC §3.1-3.6) --
# Pairs of images of different poses with >= min_correspondences correspondences (shared classes,
# and descriptor matches between nominally overlapping images) get a robust essential matrix
# (plus homography hypotheses on planar scenes); quaternion rotation fit, then translation fit
# over pose positions, then a similarity onto the nominal x, y of poses.csv. Cross-checked with COLMAP's mappers (poses.colmap.mappers)
# on the same keypoints and matches (data/<dataset>/colmap/, openable in COLMAP's GUI).
poses:
  seed: 0                     # seeds the eigensolver start vector and COLMAP's RANSAC and mappers
  pairs:
    min_correspondences: 20   # m: fewest correspondences (shared classes, plus descriptor matches) for a pair of images (>= 5)
    max_partners: 10          # per image keep the partners with most correspondences (0 = every pair)
    match_radius: 2.2         # also match descriptors of images whose nominal centres are at most this many median
                              # neighbour spacings apart (room: 2.2 x 0.25 m = 0.55 m; 0 = classes only)
    match_max_yaw_deg: 30.0   # ... and whose nominal headings differ by at most this (deg)
    match_ratio: 0.8          # descriptor match: mutual nearest neighbours, each nearer than this times the second nearest
    method: accurate          # robust estimator of essential matrix and homography: accurate (OpenCV USAC_ACCURATE) or magsac (USAC_MAGSAC: slower, slightly more accurate)
    threshold_px: 1.0         # RANSAC inlier threshold (px)
    confidence: 0.999         # RANSAC confidence (probability)
    max_iterations: 10000     # RANSAC iteration cap
    sigma0_px: 0.25           # residual floor sigma_0 of the pair weight rho*n/(sigma^2+sigma_0^2) (px)
    homography_ratio: 0.8     # a homography with >= this fraction of E's inliers adds its decompositions as hypotheses (planar scene)
  rotation:
    max_residual_deg: 2.0     # final rejection threshold on a pair's rotation residual (deg)
    robust_rounds: 4          # rejection rounds; threshold halves from 2^(rounds-1)*max_residual_deg
    tol: 1.0e-10              # stop refining when a step lowers the cost by less than this fraction
    max_iterations: 50        # cap on Newton steps
    heading_sigma_deg: 1.5    # std. dev. of the nominal heading difference of two images of one pose (deg; 0 = no heading prior)
  translation:
    max_residual_deg: 5.0     # final rejection threshold on the angle between measured and fitted direction (deg)
    robust_rounds: 4          # rejection rounds, as for rotations
    parallel_deg: 5.0         # incremental construction (SPEC 3.5): directions closer than this count as parallel; without the distance prior only poses it reaches are solved (deg)
    distance_sigma_m: 0.05    # prior on each pair's distance: its poses' nominal distance, with this std. dev. (m); fixes chains of parallel directions (a forward drive); 0 = directions only (the thesis's fit)
  refine:                     # bundle adjustment of our fit (pycolmap) on the pairs' inlier correspondences: method ours_refined
    enabled: true             # run it (and report ours_refined beside ours); room: 0.166 -> 0.091 deg, 0.44 -> 0.17 cm, +20 s CPU
    rounds: 1                 # adjust-and-filter rounds (2 x 50 iterations: castle-P19 0.27 -> 0.23 deg, 7.7 -> 6.4 cm)
    max_reprojection_px: 2.0  # after each round drop observations reprojecting worse than this (px)
    loss_scale_px: 1.0        # scale of the robust Cauchy loss (px)
    min_angle_deg: 1.5        # smallest triangulation angle of a point (deg)
    max_iterations: 10        # Ceres iterations per adjustment (room: 2 rounds x 50 gave 0.092 deg, 0.17 cm too, at 5x the time)
    position_sigma: 0.04      # prior tying each camera centre to our fitted one, in median neighbour spacings (room: 1 cm); fixes the gauge of parts sharing no point
  downstream: ours_refined    # poses the later stages use (landmark databases): ours or ours_refined (needs refine.enabled)
  colmap:
    min_num_inliers: 15       # COLMAP two-view verification: fewest inliers of a verified pair (COLMAP default 15)
    max_error_px: 4.0         # COLMAP two-view verification: RANSAC threshold (px; COLMAP default 4)
    # Which mappers cross-check our fit (each one is scored in the report when listed). global
    # only: on room it registers all four components correctly in half the incremental mapper's
    # time, while the incremental one builds a wrong model of component 2 under every option
    # tried, so it costs the default run its longest job for a number that is known wrong;
    # list incremental too to compare both.
    mappers: [global]         # any of incremental, global
    # Mapper options, by their pycolmap name (dotted for nested ones; every other one is COLMAP's
    # default). The cross-check runs once per image-graph component (one per heading on room),
    # each mapper on 1 thread (byte-identical reruns).
    incremental:              # pycolmap.IncrementalPipelineOptions
      mapper.init_min_tri_angle: 8.0     # initial pair: smallest triangulation angle (deg; default 16, which room's
      mapper.init_min_num_inliers: 50    # 25 cm baselines never reach: COLMAP then retries at half these two)
      ba_global_frames_ratio: 1.3        # global bundle adjustment after the model grew by this factor in frames ...
      ba_global_points_ratio: 1.3        # ... or in points (defaults 1.1: far more global adjustments)
      ba_global_max_refinements: 2       # refinement rounds of each global adjustment (default 5)
      mapper.ba_global_ignore_redundant_points3D: true  # global adjustment skips points that add no coverage
    global:                   # pycolmap.GlobalPipelineOptions
      mapper.ba_num_iterations: 1        # rounds of bundle adjustment and filtering (default 3)

# --- Stage "filter": keep only features with good visibility areas (thesis §6.2.2, SPEC §3.9) -----
filter:
  min_poses: 16               # drop a class seen from fewer poses than this (thesis: 16)
  component_connectivity: 8   # grid connectivity of the "largest connected component" step (4 or 8; SPEC U1)
  block: 3                    # the component must contain a complete block x block square of poses (thesis: 3)
  trim_min_neighbours: 7      # convexity trimming: keep a pose only if an 8-neighbour has >= this many
                              # of its 8 neighbours in the component (thesis: 7)
  trim_include_self: true     # the pose itself may be that neighbour (SPEC R21's alternative reading; the
                              # literal one, false, removes the centre of every lone 3 x 3 block)

# --- Stage "regions": region decomposition of the filtered visibility and the landmark database --
# One job per setting algorithm x k x eps, written to regions/<algorithm>_k<k>_e<eps>.parquet and
# landmarks/<same>.parquet (thesis real-data experiments: B.2, k 4..10, eps 0..2, delta 3).
regions:
  algorithms: [B.2, SC+LS]    # decomposition algorithms (A.1, A.2, A.3, B.1, B.2, C; SC+LS: ours)
  k: [4, 6, 8, 10]            # features every region must share (landmark size)
  eps: [0, 1, 2]              # overlap radius: every pose's eps-ball lies inside one region (hops)
  delta: 3                    # largest hole (poses): see holes
  holes: bounded              # bounded: every connected patch of uncovered k-coverable poses has
                              # <= delta poses (a robot in a hole cannot localise); thesis: the
                              # thesis's rule, a region is added only if it covers more than delta
                              # new poses, which bounds no hole (decomposition/holes.py)
  seed: 0                     # seed of the algorithms' random tie-breaking
  phi: 0.85                   # fraction parameter of Algorithm C
  views:                      # view-level settings <algorithm>_k<k>_e<eps>_views: the nodes are the
                              # database images (pose x heading), joined by a translation at one
                              # heading or a turn to the next heading; every view of a region sees
                              # its k features. delta (then in views), holes, seed, phi as above
    algorithms: [B.2, SC+LS]
    k: [4, 6]
    eps: [0]                  # hops in the view graph (translations and turns). eps >= 1 needs
                              # features seen from adjacent headings: none on room (60 deg field of
                              # view, headings 90 deg apart), where eps 1 leaves no view k-coverable

# --- Our algorithm's improvement phase, the same for regions and simulate ----------------------
# SC+LS's result is improved by price and branch on the original instance
# (landmarkdb/decomposition/colgen.py): column generation for the LP relaxation of the set cover
# over all valid regions (the columns found by an exact pricing search; its dual gives a proven
# lower bound), then a MILP over the columns found; the result replaces SC+LS's only if it has
# fewer regions and every hole <= delta. Iteration and node limits only, no time limits, so that
# results do not depend on the machine's load. null switches the phase off.
decomposition:
  improve:
    enabled: false            # off by default: on one held-out world (rect Type 2, 1000) it took SC+LS
                              # from 35 to 32 regions (bound 30) but cost ~67 CPU s against B.2's 0.03
    rounds: 30                # column-generation rounds (master LP + pricing search + hole cuts)
    columns: 200              # columns (and hole cuts) added per round, the most violated first
    pricing_nodes: 200000     # search nodes per pricing run; beyond it the bound uses the unexplored
                              # nodes' weights (still proven, weaker) and the round adds what it found
    mip_max_nodes: 2000       # branch-and-bound nodes of each improvement MILP (HiGHS mip_max_nodes)
    cut_rounds: 10            # MILP rounds that add hole cuts for holes > delta (bounded holes)
    smoothing: 0.5            # dual smoothing (Wentges): price at this mix of the best bound's duals and
                              # the master's; without it the bound zig-zags (rect Type 2: 17-34 over
                              # 16 rounds at master ~68)

# --- Target "simulate": random 2-D worlds of thesis §8.1-8.2 and their decompositions --------
# Mixture distributions are lists of components {p: weight, uniform: [low, high]} or
# {p: weight, normal: [mean, sd]}; weights sum to 1. Counts round normal samples to the nearest
# integer, and a uniform component of a count is discrete on {low..high} (so U(4,4) is exactly 4).
# Values marked "thesis" are the thesis's (SPEC §5.2); "calibrated" ones are not given there
# (Table 8.1's values are lost, SPEC U17) and were chosen as follows:
# * features.per_metre: fitted with benchmarks/simulator_calibration.py --fit so the mean number of
#   features visible per pose matches Table 8.4 (the mean is proportional to the density). Check on
#   50 worlds per setting with seeds not used for the fit (--seed 4242): 28.9 / 96.5 / 41.0 / 117.9
#   for targets 30 / 95 / 41 / 117 (sd over worlds 2.5 / 4.8 / 2.6 / 14.8).
# * world size: rectangles of N(40, 4) m per side (diagonal ~57 m, ~6,000 poses), star perimeters of
#   vertex radius N(20, 4) m (diameter ~44 m, ~3,400 poses). "Average diameter 40 m" is read as the
#   extent across the world: 40 m diagonals give about half of Table 8.2's region counts. With these
#   sizes B.2 (k 4, eps 1, delta 9; 30 worlds per setting) gave 104.5 / 43.2 / 61.9 / 29.9 regions
#   (Table 8.2: 112.6 / 42.1 / 73.1 / 30.0) and 86 / 295 / 82 / 242 poses per region (Table 8.3:
#   81 / 280 / 79 / 241); the Type 1 shortfall goes with B.2 leaving ~16-18 % of the k-coverable
#   poses uncovered there (coverage 0.85 / 0.98 / 0.82 / 0.97), not with the world size, which
#   settings 1-2 and 3-4 share.
# * obstacle shapes and sizes and the clearance: plausible indoor values, not tuned.
simulate:
  worlds: 20                  # random worlds per setting (thesis: 300)
  first_world: 1000           # reported worlds are first_world .. first_world + worlds - 1. Held
                              # out: tuning (calibration, algorithm parameters) uses indices < 1000
                              # only (benchmarks/simulator_calibration.py: 0-49 and seed 4242;
                              # SC+LS and the hole modes: 0-299 and 900-903)
  seed: 20240                 # world w of setting s uses numpy default_rng([seed, s, w])
  spacing: 0.5                # pose grid spacing (m; thesis: 50 cm)
  connectivity: 4             # pose graph: 4- or 8-neighbour grid moves (SPEC U1)
  k: 4                        # features every region must share (thesis: 4)
  eps: 1                      # overlap radius epsilon (graph hops; thesis: 1)
  delta: 9                    # the thesis's hole rule at this delta (Table 8.2; thesis: 9)
  phi: 0.85                   # fraction parameter of Algorithm C (thesis: 0.85)
  algorithms: [A.1, A.2, A.3, B.1, B.2, C, SC+LS]   # decomposition algorithms run on every world
                              # (SC+LS: ours, not the thesis's; decomposition/ours.py)
  bounded_deltas: [0, 3, 9]   # every algorithm also runs with bounded holes (every connected
                              # uncovered patch <= delta poses) at each (0: complete cover,
                              # comparable with the optimum)
  worlds_per_chunk: 10        # worlds generated and decomposed per job (parallelism; >= 1)
  optimum:                    # exact minimum (MILP over all candidate regions, delta 0) on windows:
                              # whole worlds are far too large, so each of the first worlds gives the
                              # poses inside one random square window (visibility sets unchanged)
    worlds: 8                 # first reported worlds of each setting that get a window (0 = none)
    window: 20                # window side (grid cells = poses; 20 at 0.5 m = 10 m x 10 m)
    time_limit_s: 60          # HiGHS time limit per window (s); the status says if optimality was proven
    node_limit: 2000000       # cap on the candidate search (nodes); beyond it: status "candidate limit"
  plot:                       # reports/sim/world.png: one world with one decomposition
    setting: rect-type1       # a name under simulate.settings
    world: 0                  # world index within that setting
    algorithm: B.2            # one of simulate.algorithms
  settings:
    # Setting 1: rectangular world, Type 1 features (thesis Table 8.4: 30 features per pose).
    rect-type1:
      setting: 1                      # thesis setting number (1-4)
      target_features_per_pose: 30    # thesis Table 8.4, the calibration target of features.per_metre
      perimeter:                      # rectangle: side lengths (m); calibrated (world size)
        rectangle:
          width_m: [{p: 1.0, normal: [40.0, 4.0]}]
          height_m: [{p: 1.0, normal: [40.0, 4.0]}]
      obstacles:
        count: [{p: 0.5, uniform: [6, 9]}, {p: 0.5, normal: [10, 2]}]   # thesis
        shape:                        # axis-aligned rectangles, side lengths (m); chosen, not tuned
          rectangle:
            width_m: [{p: 1.0, normal: [4.0, 1.5]}]
            height_m: [{p: 1.0, normal: [4.0, 1.5]}]
        clearance_m: 1.0              # free gap kept to the perimeter and other obstacles (m)
        attempts: 200                 # placement tries per obstacle before it is dropped
      features:
        per_metre: 6.078              # features per metre of boundary (calibrated)
        extent_deg: [{p: 1.0, normal: [25.0, 3.0]}]      # full wedge opening (deg); thesis Type 1
        range_min_m: [{p: 1.0, normal: [0.65, 0.2]}]     # d_min (m); thesis
        range_max_m: [{p: 1.0, normal: [12.5, 1.0]}]     # d_max (m); thesis Type 1
    # Setting 2: rectangular world, Type 2 features (Table 8.4: 95).
    rect-type2:
      setting: 2
      target_features_per_pose: 95
      perimeter:
        rectangle:
          width_m: [{p: 1.0, normal: [40.0, 4.0]}]
          height_m: [{p: 1.0, normal: [40.0, 4.0]}]
      obstacles:
        count: [{p: 0.5, uniform: [6, 9]}, {p: 0.5, normal: [10, 2]}]
        shape:
          rectangle:
            width_m: [{p: 1.0, normal: [4.0, 1.5]}]
            height_m: [{p: 1.0, normal: [4.0, 1.5]}]
        clearance_m: 1.0
        attempts: 200
      features:
        per_metre: 6.803
        extent_deg: [{p: 1.0, normal: [45.0, 4.0]}]      # thesis Type 2
        range_min_m: [{p: 1.0, normal: [0.65, 0.2]}]
        range_max_m: [{p: 1.0, normal: [17.5, 2.0]}]     # thesis Type 2
    # Setting 3: irregular (star-shaped) world, Type 1 features (Table 8.4: 41).
    irregular-type1:
      setting: 3
      target_features_per_pose: 41
      perimeter:
        star:
          sides: [{p: 0.1, uniform: [4, 4]}, {p: 0.45, normal: [5, 0.5]}, {p: 0.45, normal: [7, 2]}]  # thesis
          radius_m: [{p: 1.0, normal: [20.0, 4.0]}]   # distance of each vertex from the centre (m); calibrated (world size)
          angle_jitter: 0.5           # vertex angles move by up to +-1/4 of the regular spacing 2pi/sides
      obstacles:
        count: [{p: 0.5, uniform: [5, 9]}, {p: 0.5, normal: [8, 2]}]    # thesis
        shape:                        # star-shaped polygons: side count and vertex radius (m); chosen, not tuned
          star:
            sides: [{p: 1.0, normal: [5.0, 1.5]}]
            radius_m: [{p: 1.0, normal: [2.5, 0.75]}]
            angle_jitter: 0.5
        clearance_m: 1.0
        attempts: 200
      features:
        per_metre: 7.88
        extent_deg: [{p: 1.0, normal: [25.0, 3.0]}]
        range_min_m: [{p: 1.0, normal: [0.65, 0.2]}]
        range_max_m: [{p: 1.0, normal: [12.5, 1.0]}]
    # Setting 4: irregular world, Type 2 features (Table 8.4: 117).
    irregular-type2:
      setting: 4
      target_features_per_pose: 117
      perimeter:
        star:
          sides: [{p: 0.1, uniform: [4, 4]}, {p: 0.45, normal: [5, 0.5]}, {p: 0.45, normal: [7, 2]}]
          radius_m: [{p: 1.0, normal: [20.0, 4.0]}]
          angle_jitter: 0.5
      obstacles:
        count: [{p: 0.5, uniform: [5, 9]}, {p: 0.5, normal: [8, 2]}]
        shape:
          star:
            sides: [{p: 1.0, normal: [5.0, 1.5]}]
            radius_m: [{p: 1.0, normal: [2.5, 0.75]}]
            angle_jitter: 0.5
        clearance_m: 1.0
        attempts: 200
      features:
        per_metre: 8.66
        extent_deg: [{p: 1.0, normal: [45.0, 4.0]}]
        range_min_m: [{p: 1.0, normal: [0.65, 0.2]}]
        range_max_m: [{p: 1.0, normal: [17.5, 2.0]}]

# --- Stage "localize": does the landmark database find the robot? ------------------------------
# Queries that never entered the database are localized against every region database, the full
# database, same-budget baselines and the nearest database pose; reports/<d>/metrics.json gets a
# "localization" section. A rendered preset gets a query set (data/<d>/queries/); a user's dataset
# is localized if it holds its own queries/ folder in the dataset format (poses.csv there is the
# ground truth; without it only estimates and timings are reported).
localize:
  queries:
    seed: 11                  # seeds the query positions, yaws, jitter, exposure and sensor noise
    clearance_m: 0.3          # query positions keep this distance from every obstacle footprint (m)
    counts:                   # per preset: rig queries (one image per database heading, from a
                              # uniformly random base yaw) and single-image queries (random yaw)
      room: {poses: 300, single: 300}
                              # sample size: at 300 a recall's 95 % Wilson interval is at
                              # most 0.11 wide (p = 0.5; 0.07 at p = 0.9); 150 each would take ~210 CPU s
                              # off the default run (render, SIFT and 7 localizers per query) but widen
                              # it to 0.16, as wide as the gaps between the region databases: kept at 300
      room-tiny: {poses: 6, single: 6}
      room-large: {poses: 300, single: 300}  # as room's: the database grows, not the query set
      room-b: {poses: 300, single: 300}
  points:                     # 3-D landmarks (points.parquet): retained classes triangulated from the
                              # fitted poses (poses.parquet, method ours)
    max_ray_residual_deg: 0.5 # a member whose viewing ray misses the point by more is dropped (deg;
                              # the fitted headings are good to ~0.2 deg, the nominal ones to ~1 deg)
    max_size_ratio: 1.5       # largest ratio of two kept members' metric keypoint sizes
    min_members: 2            # fewest kept members of a triangulated class
    min_triangulation_deg: 1.0  # the kept rays must span at least this angle (deg; else no depth)
  settings: [B.2_k6_e1, B.2_k10_e1, SC+LS_k6_e1, SC+LS_k10_e1, B.2_k4_e0_views, SC+LS_k4_e0_views]
                              # region settings localized (all, or a list of names <algorithm>_k<k>_e<eps>
                              # of the regions grid, <algorithm>_k<k>_e<eps>_views of the view-level grid;
                              # names not in the grids are skipped): each costs one job of 8 x (number of
                              # queries) localizations (region localizer kidnapped and on-line, the
                              # setting's landmarks flat, K-cover, random, ILP, and K-cover and the full
                              # database on-line), so the default run takes six
  descriptors: representative # descriptors a landmark keeps, in every database: members (one per
                              # retained class member: the point seen from every database viewpoint,
                              # so an off-grid query finds one taken nearby) or representative (one
                              # per class, the thesis's model feature: smallest; on room's held-out poses it
                              # localized better in every database, e.g. single images in the full one
                              # 83 % against 60 % at (0.5 m, 5 deg), and matched ~10x faster)
  seed: 0                     # seeds RANSAC (per query) and the random baseline
  ilp_node_limit: 10000       # branch-and-bound node limit of the summarization ILP baseline (HiGHS,
                              # solved to relative gap 0; a node limit, not a time limit, so that the
                              # result does not depend on the machine's load; room: optimal at node 1)
  localizer:                  # matching, voting and acceptance of every database (landmarkdb.localize.LocalizeParams)
    ratio: 0.8                # Lowe's ratio test of a query descriptor's two nearest database descriptors
    solver: pnp               # planar (level camera at known height: x, y, yaw; 2-point minimal sample)
                              # or pnp (pycolmap 6-DoF, where a hypothesis has >= pnp_min_matches)
    max_error_px: 6.0         # RANSAC and scoring inlier threshold on the reprojection error (px)
    min_inliers: 8            # every database: a pose needs this many inliers among all the query's matches
    min_votes: 2              # region localizer: a region with fewer matched landmarks is no candidate
    pnp_min_matches: 6        # fewer matches: the planar solver even with solver pnp (chosen on room:
                              # at 6 instead of 12 single images localized as often, the region
                              # localizer's at a third of the CPU; the planar RANSAC is Python)
    ransac_trials: 50         # planar RANSAC's maximum trials (2-point samples: 99 % at 30 % inliers)
    max_candidates: 5         # region localizer: candidates solved, in order of votes then neighbourhood
                              # support, plus every region tied with the last
    stop_inlier_share: 0.6    # region localizer: no further hypothesis once a pose explains this share
                              # of the query's matches (chosen on room, where the median pose within
                              # (0.25 m, 2 deg) of the flat localizers explains 60-74 % of them)
    exact_match_max: 5000     # databases up to this many descriptors: exact 2-NN, else FLANN kd-trees
    flann_checks: 64          # FLANN leaves visited per query descriptor

# --- Stage "tracking": a moving robot tracked with the landmark databases ----------------------
# A rendered preset gets trajectories (data/<d>/trajectories/<name>/: images of a camera rig at the
# database's heading offsets around the robot's heading, per-frame true pose, noisy wheel odometry);
# a user's dataset is tracked on every folder it holds there in the same format (README). Trackers:
# sigma-MCL (seed 001), EKF with a known map, active and measuring everything (seed 002), the
# single-frame localizer per frame and dead reckoning, each with the whole rig and with its forward
# camera alone; data/<d>/tracking/<method>_<trajectory>.parquet, metrics.json section "tracking".
tracking:
  seed: 5                     # seeds paths, odometry noise, rendering jitter and every filter
  trajectories:               # per preset: free-floor margin around the sampling area (m) and paths (name: frames)
    room: {margin_m: 0.5, frames: {walk-a: 300, walk-b: 300, walk-c: 300}}
                              # sample size: the recoveries are one per trajectory (3 here),
                              # so fewer trajectories or frames (each ~230 CPU s of render, SIFT and
                              # trackers) would leave convergence and recovery barely measured: kept
    room-tiny: {margin_m: 1.0, frames: {walk-a: 30}}
    room-large: {margin_m: 0.5, frames: {walk-a: 300, walk-b: 300, walk-c: 300}}  # as room's
  databases:                  # "full", region settings (<algorithm>_k<k>_e<eps>, view-level ..._views) and
                              # same-size baselines (kcover_ / ilp_ / random_ + a setting: exactly as many
                              # landmarks as its region database, chosen without regions)
    - full
    - SC+LS_k8_e1             # pose-level regions: k landmarks shared by all four headings of a region
    - SC+LS_k4_e0_views       # view-level regions: every view of a region sees its k landmarks, so a
                              # forward camera alone does too (a pose-level region's k may lie behind it)
    - kcover_SC+LS_k8_e1      # the same-size baselines of both: do the regions, or any that many
    - ilp_SC+LS_k8_e1         # landmarks, do the work?
    - kcover_SC+LS_k4_e0_views
    - ilp_SC+LS_k4_e0_views
  floor:                      # free floor of paths, unknown starts and kidnappings: the sampling area
    margin_m: 0.5             # ... (grid bounding box) grown by this margin (m; a preset's own above),
    clearance_m: 0.3          # ... inside the room and farther than this from walls and boxes (m)
  path:                       # smooth random paths (landmarkdb.tracking.trajectory)
    step_min_m: 0.10          # shortest step per frame (m; sharp turns)
    step_max_m: 0.20          # longest step per frame (m; straight stretches)
    max_turn_deg: 10.0        # largest heading change per frame (deg)
    lookahead_m: 1.2          # an arc this long must stay on the free floor before a step (m)
    waypoint_clearance_m: 0.7 # waypoints keep this distance from the free floor's edge (m; > turning radius)
    waypoint_radius_m: 0.3    # a waypoint counts as reached this close (m)
    patience: 60              # frames before an unreached waypoint is replaced
  odometry:                   # wheel-odometry error per step (sd), for the rendered odometry and the filters
    translation_per_m: 0.05   # sd of dx, dy per metre of the step (fraction)
    translation_floor_m: 0.002  # ... plus this (m)
    rotation_per_rad: 0.05    # sd of dyaw per radian turned (fraction)
    rotation_per_m_deg: 1.0   # ... plus this per metre travelled (deg/m)
    rotation_floor_deg: 0.2   # ... plus this (deg)
  mcl:                        # sigma-MCL (landmarkdb.tracking.mcl)
    particles: 300            # particles (seed 001: 100-500)
    phi: 0.8                  # share of the motion proposal; the rest from the dual proposal (seed 001: 0.8)
    hypotheses: 50            # random match pairs solved for a pose per frame (seed 001: K ~ 100 subsets;
                              # 50 halves the cost, ~0.5 ms per pair, and still draws several all-inlier pairs)
    jitter_m: 0.03            # dual-proposal particles: position jitter around their hypothesis (m)
    jitter_deg: 1.5           # ... and heading jitter (deg)
    kde_bandwidth_m: 0.25     # kernel density of the predicted belief: position bandwidth (m)
    kde_bandwidth_deg: 10.0   # ... heading bandwidth (deg)
    kidnap_prior: 0.05        # share of a uniform density over the free floor in the predicted belief
    estimate_radius_m: 0.4    # estimate: mean of the particles this close to the densest one (m)
    estimate_radius_deg: 20.0 # ... and this close in heading (deg)
    mixture: balance          # weights of the motion and dual samples: balance (one importance weight
                              # p(y|s) Bel(s) / (phi Bel(s) + (1 - phi) q_dual(s)) for every sample) or
                              # separate (each set normalised on its own, the dual set always 1 - phi of
                              # the mass: wrong hypotheses of a forward camera's few matches then take
                              # over; landmarkdb.tracking.mcl)
    sigma_px: 15.0            # observation likelihood: reprojection noise of a right match (px): the
                              # recording's own camera error (1 deg yaw jitter per image, ~10 px at this
                              # focal length) plus the 3-D points' error; 3 px made one frame's likelihood too
                              # sharp for a smooth cloud (tuned on room walk-c only, forward camera, view-level
                              # regions: 52 % of frames within at 3 px, 67 % at 10, 82 % at 15 and 20)
    outlier_prob: 0.5         # ... prior probability that a match is wrong (uniform over the image)
  ekf:                        # EKF with the map's 3-D points known (landmarkdb.tracking.ekf)
    sigma_px: 3.0             # measurement noise (px)
    gate_chi2: 9.21           # innovation gate (Mahalanobis distance squared; chi2 99 % at 2 dof)
    measurements: 3           # active variant: landmarks measured per frame, most uncertain first (seed 002)
    init_sigma_m: 0.3         # covariance at the first fix: position sd (m)
    init_sigma_deg: 10.0      # ... heading sd (deg)
    # relocalization: a filter that has lost track (a kidnapping, a wrong first fix) sees every
    # right match outside its gate, and without a restart it never recovers
    min_gated: 2              # a frame fails the gate test when fewer of its matches pass the gate
                              # (2: one wrong match passing by chance does not hide a lost filter)
    relocalize_after: 3       # ... and after this many consecutive failing frames the filter restarts
                              # from the frame's single-frame fix (a few frames: one bad frame is no loss)
    fix_min_inliers: 5        # a fix (start or restart): the best pair hypothesis, accepted when at
                              # least this many matches reproject within fix_max_error_px of it
    fix_max_error_px: 6.0     # ... (px; the localizer's inlier threshold, localize.localizer.max_error_px)
  switching:                  # region switching (tracker mcl-switch, region databases only;
                              # landmarkdb.tracking.switching): a located cloud matches only the landmarks
                              # of the regions it is in and their overlap neighbours, and skips the dual
                              # proposal; otherwise the whole database and the full sigma-MCL step
    concentrated_share: 0.8   # located: at least this share of the particles within the estimate radii
    min_explained: 3          # ... and at least this many of the frame's matches within max_error_px of
                              # the estimate (fewer: the robot left the searched regions or was carried off)
    max_error_px: 15.0        # ... (px; the likelihood's sigma_px: at the localizer's 6 px a forward camera's
                              # ~12 matches left the cloud "not located" on half the frames; tuned on room
                              # walk-c only: forward 88 % within at 6 px and 4 matches, 96 % at 15 px and 3,
                              # mean CPU per frame 6.8 -> 3.6 ms)
  protocol:
    kidnap_fraction: 0.5      # the robot is carried away before this share of the frames (0 = never)
    kidnap_min_distance_m: 2.0  # ... to a recorded frame at least this far from where it was (m)
    kidnap_min_after: 100     # ... with at least this many frames left after it
    max_error_m: 0.2          # a frame is within when its position error is at most this (m; seed 001)
    max_error_deg: 6.0        # ... and its heading error at most this (deg; seed 001)
    stable_frames: 10         # converged/recovered: the first frame from which this many are within

# --- Stage "report": metrics.json and the HTML page --------------------------------------------
report:
  stage_times:                # the "stage_times" entry of metrics.json (landmarkdb/report/times.py)
    workers: [1, 2, 4, 8, 32] # numbers of workers (cores or cluster jobs) for which the run's wall time is
                              # predicted from the measured job times (list scheduling on the job DAG)
