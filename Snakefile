# landmarkdb: raw images -> SIFT features -> feature classes -> poses -> filtering -> regions -> report.
# Thin entry file: config, validation and glue live in workflow/rules/common.smk, one rule file per stage.
from snakemake.utils import min_version

min_version("9.0")


configfile: "config.yaml"


include: "workflow/rules/common.smk"
include: "workflow/rules/render.smk"
include: "workflow/rules/features.smk"


rule all:
    input:
        features=f"data/{DATASET}/features.parquet",


# Partial targets, one per stage: `snakemake --cores 2 <stage>`.
rule render:
    localrule: True
    input:
        dataset_inputs(DATASET),


rule features:
    localrule: True
    input:
        f"data/{DATASET}/features.parquet",
