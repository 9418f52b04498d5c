# Glue shared by all stages: config validation, dataset paths, wildcard constraints.
import re

from snakemake.utils import validate

from landmarkdb.config import validate_config

# Our check first: it names every offending key in one line each (and checks preset geometry);
# snakemake's validate then applies the same schema as the workflow's formal contract.
validate_config(config, workflow.source_path("../schemas/config.schema.yaml"))
validate(config, "../schemas/config.schema.yaml")

DATASET = config["dataset"]
PRESETS = config["render"]["presets"]


wildcard_constraints:
    dataset=r"[A-Za-z0-9_.\-]+",
    chunk=r"\d+",


def is_preset(dataset):
    """A synthetic preset is rendered by the pipeline; any other dataset must already exist."""
    return dataset in PRESETS


def dataset_inputs(dataset):
    """The dataset-format files every stage reads (images/, poses.csv, camera.yaml)."""
    root = f"data/{dataset}"
    return {
        "images": f"{root}/images",
        "poses": f"{root}/poses.csv",
        "camera": f"{root}/camera.yaml",
    }
