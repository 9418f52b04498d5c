$schema: "https://json-schema.org/draft/2020-12/schema"
description: landmarkdb pipeline configuration (config.yaml)
type: object
additionalProperties: false
required: [dataset, render, features, pose_graph, classes, filter, regions, poses, decomposition, simulate, localize]

$defs:
  positive: {type: number, exclusiveMinimum: 0}
  nonnegative: {type: number, minimum: 0}
  xy: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
  colmap_options:  # pycolmap pipeline options by (dotted) name, numeric or boolean values
    type: object
    additionalProperties: {type: [number, boolean]}
  mixture:  # simulate: a mixture distribution, list of {p, uniform: [low, high]} or {p, normal: [mean, sd]}
    type: array
    minItems: 1
    items:
      type: object
      additionalProperties: false
      required: [p]
      minProperties: 2
      maxProperties: 2
      properties:
        p: {type: number, minimum: 0, maximum: 1}
        uniform: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
        normal:
          type: array
          prefixItems: [{type: number}, {$ref: "#/$defs/nonnegative"}]
          minItems: 2
          maxItems: 2
  sim_shape:  # simulate: an axis-aligned rectangle or a star-shaped polygon
    type: object
    minProperties: 1
    maxProperties: 1
    additionalProperties: false
    properties:
      rectangle:
        type: object
        additionalProperties: false
        required: [width_m, height_m]
        properties:
          width_m: {$ref: "#/$defs/mixture"}
          height_m: {$ref: "#/$defs/mixture"}
      star:
        type: object
        additionalProperties: false
        required: [sides, radius_m, angle_jitter]
        properties:
          sides: {$ref: "#/$defs/mixture"}
          radius_m: {$ref: "#/$defs/mixture"}
          angle_jitter: {type: number, minimum: 0, maximum: 1}
  sim_setting:  # simulate: one synthetic setting of thesis §8.2
    type: object
    additionalProperties: false
    required: [setting, target_features_per_pose, perimeter, obstacles, features]
    properties:
      setting: {type: integer, minimum: 1, maximum: 99}
      target_features_per_pose: {$ref: "#/$defs/positive"}
      perimeter: {$ref: "#/$defs/sim_shape"}
      obstacles:
        type: object
        additionalProperties: false
        required: [count, shape, clearance_m, attempts]
        properties:
          count: {$ref: "#/$defs/mixture"}
          shape: {$ref: "#/$defs/sim_shape"}
          clearance_m: {$ref: "#/$defs/nonnegative"}
          attempts: {type: integer, minimum: 1, maximum: 100000}
      features:
        type: object
        additionalProperties: false
        required: [per_metre, extent_deg, range_min_m, range_max_m]
        properties:
          per_metre: {$ref: "#/$defs/nonnegative"}
          extent_deg: {$ref: "#/$defs/mixture"}
          range_min_m: {$ref: "#/$defs/mixture"}
          range_max_m: {$ref: "#/$defs/mixture"}
  preset:
    type: object
    additionalProperties: false
    required: [seed, room_size, grid, headings_deg, camera, jitter, exposure, obstacles, textures, supersampling]
    properties:
      seed: {type: integer, minimum: 0}
      room_size:
        type: array
        items: {$ref: "#/$defs/positive"}
        minItems: 3
        maxItems: 3
      grid:
        type: object
        additionalProperties: false
        required: [shape, spacing, origin]
        properties:
          shape:
            type: array
            items: {type: integer, minimum: 1}
            minItems: 2
            maxItems: 2
          spacing: {$ref: "#/$defs/positive"}
          origin: {$ref: "#/$defs/xy"}
      headings_deg:
        type: array
        items: {type: number, minimum: -360, maximum: 360}
        minItems: 1
        uniqueItems: true
      camera:
        type: object
        additionalProperties: false
        required: [width, height, hfov_deg, height_m]
        properties:
          width: {type: integer, minimum: 16}
          height: {type: integer, minimum: 16}
          hfov_deg: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 170}
          height_m: {$ref: "#/$defs/positive"}
      jitter:
        type: object
        additionalProperties: false
        required: [position_m, yaw_deg, tilt_deg]
        properties:
          position_m: {$ref: "#/$defs/nonnegative"}
          yaw_deg: {$ref: "#/$defs/nonnegative"}
          tilt_deg: {$ref: "#/$defs/nonnegative"}
      exposure:
        type: object
        additionalProperties: false
        required: [gain_sigma, noise_sigma]
        properties:
          gain_sigma: {type: number, minimum: 0, maximum: 0.5}
          noise_sigma: {$ref: "#/$defs/nonnegative"}
      obstacles:
        type: array
        items:
          type: array
          items: {type: number}
          minItems: 5
          maxItems: 5
      textures:
        type: object
        additionalProperties: false
        required: [texels_per_m, posters, repeated_posters, floor_tile_m]
        properties:
          texels_per_m: {type: integer, minimum: 20, maximum: 2000}
          posters: {type: integer, minimum: 0}
          repeated_posters: {type: integer, minimum: 0}
          floor_tile_m: {$ref: "#/$defs/positive"}
      supersampling: {type: integer, minimum: 1, maximum: 8}

properties:
  dataset:
    type: string
    pattern: "^[A-Za-z0-9_][A-Za-z0-9_.-]*$"
    maxLength: 100
    description: folder under data/ to process (one plain folder name, not . or ..)
  render:
    type: object
    additionalProperties: false
    required: [presets]
    properties:
      presets:
        type: object
        additionalProperties: {$ref: "#/$defs/preset"}
  features:
    type: object
    additionalProperties: false
    required: [chunks, sift]
    properties:
      chunks: {type: integer, minimum: 1, maximum: 4096}
      sift:
        type: object
        additionalProperties: false
        required: [nfeatures, n_octave_layers, contrast_threshold, edge_threshold, sigma]
        properties:
          nfeatures: {type: integer, minimum: 0}
          n_octave_layers: {type: integer, minimum: 1, maximum: 10}
          contrast_threshold: {$ref: "#/$defs/positive"}
          edge_threshold: {$ref: "#/$defs/positive"}
          sigma: {$ref: "#/$defs/positive"}
  filter:
    type: object
    additionalProperties: false
    required: [min_poses, component_connectivity, block, trim_min_neighbours, trim_include_self]
    properties:
      min_poses: {type: integer, minimum: 1}
      component_connectivity: {enum: [4, 8]}
      block: {type: integer, minimum: 1}
      trim_min_neighbours: {type: integer, minimum: 0, maximum: 8}
      trim_include_self: {type: boolean}
  decomposition:  # our algorithm's improvement phase (landmarkdb.decomposition.colgen.ColgenParams)
    type: object
    additionalProperties: false
    required: [improve]
    properties:
      improve:
        oneOf:
          - type: "null"  # off: SC+LS's own result
          - type: object
            additionalProperties: false
            required: [enabled, rounds, columns, pricing_nodes, mip_max_nodes, cut_rounds, smoothing]
            properties:
              enabled: {type: boolean}
              rounds: {type: integer, minimum: 1}
              columns: {type: integer, minimum: 1}
              pricing_nodes: {type: integer, minimum: 1}
              mip_max_nodes: {type: integer, minimum: 1}
              cut_rounds: {type: integer, minimum: 1}
              smoothing: {type: number, minimum: 0, exclusiveMaximum: 1}
  regions:
    type: object
    additionalProperties: false
    required: [algorithms, k, eps, delta, holes, seed, phi, views]
    properties:
      algorithms:  # the names of landmarkdb.decomposition.ALGORITHMS
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [A.1, A.2, A.3, B.1, B.2, C, SC+LS]}
      k: {type: array, minItems: 1, uniqueItems: true, items: {type: integer, minimum: 1}}
      eps: {type: array, minItems: 1, uniqueItems: true, items: {type: integer, minimum: 0}}
      delta: {type: integer, minimum: 0}
      holes: {enum: [bounded, thesis]}  # landmarkdb.decomposition.HOLE_MODES
      seed: {type: integer, minimum: 0}
      phi: {type: number, exclusiveMinimum: 0, maximum: 1}
      views:  # view-level settings: the same grid as above, over the views (database images)
        type: object
        additionalProperties: false
        required: [algorithms, k, eps]
        properties:
          algorithms: {type: array, minItems: 1, uniqueItems: true, items: {enum: [A.1, A.2, A.3, B.1, B.2, C, SC+LS]}}
          k: {type: array, minItems: 1, uniqueItems: true, items: {type: integer, minimum: 1}}
          eps: {type: array, minItems: 1, uniqueItems: true, items: {type: integer, minimum: 0}}
  pose_graph:
    type: object
    additionalProperties: false
    required: [graph, connectivity, snap_spacing, knn, radius, scale_counts]
    properties:
      graph: {enum: [auto, grid, rng, knn, radius]}
      connectivity: {enum: [4, 8]}
      snap_spacing: {oneOf: [{type: "null"}, {$ref: "#/$defs/positive"}]}
      knn: {type: integer, minimum: 1}
      scale_counts: {type: boolean}
      radius: {$ref: "#/$defs/positive"}
      max_grid_offset: {anyOf: [{$ref: "#/$defs/positive"}, {type: "null"}]}
  classes:
    type: object
    additionalProperties: false
    required: [eps, tau, blocks, geometry, truth]
    properties:
      eps: {type: integer, minimum: 1}
      tau: {$ref: "#/$defs/positive"}
      blocks: {type: integer, minimum: 1, maximum: 4096}
      geometry:
        type: object
        additionalProperties: false
        required: [max_ray_residual_deg, max_size_ratio, max_excluded_fraction]
        properties:
          max_ray_residual_deg: {type: number, minimum: 0, maximum: 180}
          max_size_ratio: {type: number, minimum: 1}
          max_excluded_fraction: {type: number, minimum: 0, maximum: 1}
      truth:
        type: object
        additionalProperties: false
        required: [tolerance_m, tolerance_rel, scale_ratio, angle_deg]
        properties:
          tolerance_m: {$ref: "#/$defs/positive"}
          tolerance_rel: {$ref: "#/$defs/nonnegative"}
          scale_ratio: {type: number, minimum: 1}
          angle_deg: {type: number, minimum: 0, maximum: 180}
  poses:
    type: object
    additionalProperties: false
    required: [seed, pairs, rotation, translation, refine, downstream, colmap]
    properties:
      seed: {type: integer, minimum: 0}
      pairs:
        type: object
        additionalProperties: false
        required: [min_correspondences, max_partners, match_radius, match_max_yaw_deg, match_ratio, method, threshold_px, confidence, max_iterations, sigma0_px, homography_ratio]
        properties:
          min_correspondences: {type: integer, minimum: 5}
          max_partners: {type: integer, minimum: 0}
          match_radius: {$ref: "#/$defs/nonnegative"}
          match_max_yaw_deg: {type: number, minimum: 0, maximum: 180}
          match_ratio: {type: number, exclusiveMinimum: 0, maximum: 1}
          method: {enum: [magsac, accurate]}
          threshold_px: {$ref: "#/$defs/positive"}
          confidence: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
          max_iterations: {type: integer, minimum: 1}
          sigma0_px: {$ref: "#/$defs/positive"}
          homography_ratio: {type: number, exclusiveMinimum: 0}
      rotation:
        type: object
        additionalProperties: false
        required: [max_residual_deg, robust_rounds, tol, max_iterations, heading_sigma_deg]
        properties:
          max_residual_deg: {type: number, exclusiveMinimum: 0, maximum: 180}
          robust_rounds: {type: integer, minimum: 1, maximum: 10}
          tol: {$ref: "#/$defs/positive"}
          max_iterations: {type: integer, minimum: 1}
          heading_sigma_deg: {$ref: "#/$defs/nonnegative"}
      translation:
        type: object
        additionalProperties: false
        required: [max_residual_deg, robust_rounds, parallel_deg, distance_sigma_m]
        properties:
          max_residual_deg: {type: number, exclusiveMinimum: 0, maximum: 180}
          robust_rounds: {type: integer, minimum: 1, maximum: 10}
          parallel_deg: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 90}
          distance_sigma_m: {$ref: "#/$defs/nonnegative"}
      refine:
        type: object
        additionalProperties: false
        required: [enabled, rounds, max_reprojection_px, loss_scale_px, min_angle_deg, max_iterations, position_sigma]
        properties:
          enabled: {type: boolean}
          rounds: {type: integer, minimum: 1}
          max_reprojection_px: {$ref: "#/$defs/positive"}
          loss_scale_px: {$ref: "#/$defs/positive"}
          min_angle_deg: {$ref: "#/$defs/nonnegative"}
          max_iterations: {type: integer, minimum: 1}
          position_sigma: {$ref: "#/$defs/positive"}
      downstream: {enum: [ours, ours_refined]}
      colmap:
        type: object
        additionalProperties: false
        required: [min_num_inliers, max_error_px, mappers, incremental, global]
        properties:
          min_num_inliers: {type: integer, minimum: 5}
          max_error_px: {$ref: "#/$defs/positive"}
          mappers:  # the COLMAP mappers run and scored
            type: array
            minItems: 1
            uniqueItems: true
            items: {enum: [incremental, global]}
          incremental: {$ref: "#/$defs/colmap_options"}
          global: {$ref: "#/$defs/colmap_options"}
  simulate:
    type: object
    additionalProperties: false
    required: [worlds, first_world, seed, spacing, connectivity, k, eps, delta, phi, algorithms,
               bounded_deltas, worlds_per_chunk, optimum, plot, settings]
    properties:
      worlds: {type: integer, minimum: 1}
      first_world: {type: integer, minimum: 0}
      seed: {type: integer, minimum: 0}
      spacing: {$ref: "#/$defs/positive"}
      connectivity: {enum: [4, 8]}
      k: {type: integer, minimum: 1}
      eps: {type: integer, minimum: 0}
      delta: {type: integer, minimum: 0}
      phi: {type: number, exclusiveMinimum: 0, maximum: 1}
      algorithms:
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [A.1, A.2, A.3, B.1, B.2, C, SC+LS]}
      bounded_deltas:  # hole bounds run besides the thesis's rule at delta on every world
        type: array
        uniqueItems: true
        items: {type: integer, minimum: 0}
      worlds_per_chunk: {type: integer, minimum: 1}
      optimum:  # exact minimum on windows of the first worlds
        type: object
        additionalProperties: false
        required: [worlds, window, time_limit_s, node_limit]
        properties:
          worlds: {type: integer, minimum: 0}
          window: {type: integer, minimum: 1}
          time_limit_s: {$ref: "#/$defs/positive"}
          node_limit: {type: integer, minimum: 1}
      plot:  # reports/sim/world.png
        type: object
        additionalProperties: false
        required: [setting, world, algorithm]
        properties:
          setting: {type: string}
          world: {type: integer, minimum: 0}
          algorithm: {enum: [A.1, A.2, A.3, B.1, B.2, C, SC+LS]}
      settings:
        type: object
        minProperties: 1
        propertyNames: {pattern: "^[A-Za-z0-9_.-]+$"}
        additionalProperties: {$ref: "#/$defs/sim_setting"}
  localize:
    type: object
    additionalProperties: false
    required: [queries, points, settings, descriptors, seed, ilp_node_limit, localizer]
    properties:
      settings:
        oneOf:
          - {const: all}
          - {type: array, items: {type: string, pattern: "^[A-Za-z0-9.+-]+_k[0-9]+_e[0-9]+(_views)?$"}}
      descriptors: {enum: [members, representative]}
      seed: {type: integer, minimum: 0}
      ilp_node_limit: {type: integer, minimum: 1}
      localizer:
        type: object
        additionalProperties: false
        required: [ratio, solver, max_error_px, min_inliers, min_votes, pnp_min_matches,
                   ransac_trials, max_candidates, stop_inlier_share, exact_match_max, flann_checks]
        properties:
          ratio: {type: number, exclusiveMinimum: 0, maximum: 1}
          solver: {enum: [planar, pnp]}
          max_error_px: {$ref: "#/$defs/positive"}
          min_inliers: {type: integer, minimum: 3}
          min_votes: {type: integer, minimum: 1}
          pnp_min_matches: {type: integer, minimum: 4}
          ransac_trials: {type: integer, minimum: 1}
          max_candidates: {type: integer, minimum: 1}
          stop_inlier_share: {type: number, exclusiveMinimum: 0, maximum: 1}
          exact_match_max: {type: integer, minimum: 0}
          flann_checks: {type: integer, minimum: 1}
      queries:
        type: object
        additionalProperties: false
        required: [seed, clearance_m, counts]
        properties:
          seed: {type: integer, minimum: 0}
          clearance_m: {type: number, minimum: 0}
          counts:
            type: object
            additionalProperties:
              type: object
              additionalProperties: false
              required: [poses, single]
              properties:
                poses: {type: integer, minimum: 0}
                single: {type: integer, minimum: 0}
      points:
        type: object
        additionalProperties: false
        required: [max_ray_residual_deg, max_size_ratio, min_members, min_triangulation_deg]
        properties:
          max_ray_residual_deg: {$ref: "#/$defs/positive"}
          max_size_ratio: {type: number, minimum: 1}
          min_members: {type: integer, minimum: 2}
          min_triangulation_deg: {type: number, minimum: 0}
  tracking:
    type: object
    additionalProperties: false
    required: [seed, trajectories, databases, floor, path, odometry, mcl, ekf, switching, protocol]
    properties:
      seed: {type: integer, minimum: 0}
      trajectories:
        type: object
        additionalProperties:
          type: object
          additionalProperties: false
          required: [margin_m, frames]
          properties:
            margin_m: {$ref: "#/$defs/nonnegative"}
            frames:
              type: object
              propertyNames: {pattern: "^[A-Za-z0-9-]+$"}
              additionalProperties: {type: integer, minimum: 2}
      databases:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: string, pattern: "^(full|((kcover|random|ilp)_)?[A-Za-z0-9.+-]+_k[0-9]+_e[0-9]+(_views)?)$"}
      floor:
        type: object
        additionalProperties: false
        required: [margin_m, clearance_m]
        properties:
          margin_m: {$ref: "#/$defs/nonnegative"}
          clearance_m: {$ref: "#/$defs/nonnegative"}
      path:
        type: object
        additionalProperties: false
        required: [step_min_m, step_max_m, max_turn_deg, lookahead_m, waypoint_clearance_m,
                   waypoint_radius_m, patience]
        properties:
          step_min_m: {$ref: "#/$defs/positive"}
          step_max_m: {$ref: "#/$defs/positive"}
          max_turn_deg: {type: number, exclusiveMinimum: 0, maximum: 90}
          lookahead_m: {$ref: "#/$defs/positive"}
          waypoint_clearance_m: {$ref: "#/$defs/nonnegative"}
          waypoint_radius_m: {$ref: "#/$defs/positive"}
          patience: {type: integer, minimum: 1}
      odometry:
        type: object
        additionalProperties: false
        required: [translation_per_m, translation_floor_m, rotation_per_rad, rotation_per_m_deg,
                   rotation_floor_deg]
        properties:
          translation_per_m: {$ref: "#/$defs/nonnegative"}
          translation_floor_m: {$ref: "#/$defs/nonnegative"}
          rotation_per_rad: {$ref: "#/$defs/nonnegative"}
          rotation_per_m_deg: {$ref: "#/$defs/nonnegative"}
          rotation_floor_deg: {$ref: "#/$defs/nonnegative"}
      mcl:
        type: object
        additionalProperties: false
        required: [particles, phi, hypotheses, jitter_m, jitter_deg, kde_bandwidth_m, kde_bandwidth_deg,
                   kidnap_prior, estimate_radius_m, estimate_radius_deg, mixture, sigma_px, outlier_prob]
        properties:
          particles: {type: integer, minimum: 10, maximum: 100000}
          phi: {type: number, minimum: 0, maximum: 1}
          hypotheses: {type: integer, minimum: 0}
          jitter_m: {$ref: "#/$defs/nonnegative"}
          jitter_deg: {$ref: "#/$defs/nonnegative"}
          kde_bandwidth_m: {$ref: "#/$defs/positive"}
          kde_bandwidth_deg: {$ref: "#/$defs/positive"}
          kidnap_prior: {type: number, exclusiveMinimum: 0, maximum: 1}
          estimate_radius_m: {$ref: "#/$defs/positive"}
          estimate_radius_deg: {$ref: "#/$defs/positive"}
          mixture: {enum: [balance, separate]}
          sigma_px: {$ref: "#/$defs/positive"}
          outlier_prob: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
      ekf:
        type: object
        additionalProperties: false
        required: [sigma_px, gate_chi2, measurements, init_sigma_m, init_sigma_deg, min_gated,
                   relocalize_after, fix_min_inliers, fix_max_error_px]
        properties:
          sigma_px: {$ref: "#/$defs/positive"}
          gate_chi2: {$ref: "#/$defs/positive"}
          measurements: {type: integer, minimum: 1}
          init_sigma_m: {$ref: "#/$defs/positive"}
          init_sigma_deg: {$ref: "#/$defs/positive"}
          min_gated: {type: integer, minimum: 1}
          relocalize_after: {type: integer, minimum: 1}
          fix_min_inliers: {type: integer, minimum: 2}
          fix_max_error_px: {$ref: "#/$defs/positive"}
      switching:
        type: object
        additionalProperties: false
        required: [concentrated_share, min_explained, max_error_px]
        properties:
          concentrated_share: {type: number, exclusiveMinimum: 0, maximum: 1}
          min_explained: {type: integer, minimum: 1}
          max_error_px: {$ref: "#/$defs/positive"}
      protocol:
        type: object
        additionalProperties: false
        required: [kidnap_fraction, kidnap_min_distance_m, kidnap_min_after, max_error_m, max_error_deg,
                   stable_frames]
        properties:
          kidnap_fraction: {type: number, minimum: 0, exclusiveMaximum: 1}
          kidnap_min_distance_m: {$ref: "#/$defs/nonnegative"}
          kidnap_min_after: {type: integer, minimum: 1}
          max_error_m: {$ref: "#/$defs/positive"}
          max_error_deg: {$ref: "#/$defs/positive"}
          stable_frames: {type: integer, minimum: 1}
  report:
    type: object
    additionalProperties: false
    required: [stage_times]
    properties:
      stage_times:
        type: object
        additionalProperties: false
        required: [workers]
        properties:
          workers:
            type: array
            items: {type: integer, minimum: 1}
            minItems: 1
            uniqueItems: true
