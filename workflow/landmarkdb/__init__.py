"""landmarkdb: landmark databases for view-based robot navigation.

Pure algorithms on arrays and Arrow tables; Snakemake and Parquet live only at the edges
(``workflow/rules`` and ``workflow/scripts``). One home per stage (rule file -> package):

    render.smk    render/         scene, room, textures, capture, raycast, presets, synthesize
    features.smk  features
    classes.smk   classes/        equivalence, geometry, truth, tables, match, gather
    poses.smk     poses/          pairs, motion, image_matching, rotation_fit, translation_fit, fit,
                                  refine, colmap, metrics, tables
    filter.smk    filtering
    regions.smk   regions, decomposition/, landmarks
    localize.smk  localize/
    tracking.smk  tracking/
    report.smk    report/         (+ metrics: metrics.json)
    simulate.smk  simulator/      (+ runs, summary)

Shared by the stages: errors, logs, stage, artifacts (the script edge), config, dataset, camera
(with the level-camera convention), quaternion, alignment, pose_graph, world, thesis (the
thesis's reference numbers); dataset import and export: colmap_io, colmap_files, import_poses,
audit.
"""

__version__ = "0.1.0"
