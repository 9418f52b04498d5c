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

# --- Stage "features": SIFT keypoints and descriptors (OpenCV) -------------------------------
features:
  chunks: 8                   # image chunks processed as separate jobs (parallelism; >= 1)
  sift:
    nfeatures: 0              # keep the best N keypoints per image (0 = all)
    n_octave_layers: 3        # scale levels per octave (Lowe: 3)
    contrast_threshold: 0.04  # DoG contrast threshold (OpenCV default 0.04)
    edge_threshold: 10.0      # principal-curvature ratio threshold (Lowe: 10)
    sigma: 1.6                # Gaussian blur of the first octave (px)
