"""Snakemake script of rule render_dataset: render a synthetic preset and its ground truth."""

from landmarkdb import stage
from landmarkdb.render.synthesize import synthesize_dataset


def main(snakemake):
    out = snakemake.output
    synthesize_dataset(
        snakemake.params.preset,
        images_dir=out.images,
        poses_csv=out.poses,
        camera_yaml=out.camera,
        scene_json=out.scene,
        cameras_parquet=out.cameras,
        threads=snakemake.threads,
    )


stage.run(snakemake, main)  # noqa: F821 (injected by Snakemake)
