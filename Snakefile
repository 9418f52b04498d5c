# landmarkdb: raw images -> SIFT features -> feature classes -> poses -> filtering -> regions -> report.
# Thin entry file: config, validation and glue live in workflow/rules/common.smk, one rule file per stage.
from snakemake.utils import min_version

min_version("9.0")


configfile: "config.yaml"


include: "workflow/rules/common.smk"
include: "workflow/rules/render.smk"
include: "workflow/rules/features.smk"
include: "workflow/rules/classes.smk"
include: "workflow/rules/poses.smk"
include: "workflow/rules/filter.smk"
include: "workflow/rules/regions.smk"
include: "workflow/rules/localize.smk"
include: "workflow/rules/tracking.smk"
include: "workflow/rules/report.smk"
include: "workflow/rules/simulate.smk"


rule all:
    input:
        features=f"data/{DATASET}/features.parquet",
        classes=f"data/{DATASET}/classes.parquet",
        visibility=f"data/{DATASET}/visibility.parquet",
        classes_metrics=f"data/{DATASET}/metrics/classes.json",
        classes_truth=[f"data/{DATASET}/metrics/classes_truth.json"] if is_preset(DATASET) else [],
        pairs=f"data/{DATASET}/pairs.parquet",
        poses=f"data/{DATASET}/poses.parquet",
        poses_metrics=f"data/{DATASET}/metrics/poses.json",
        filtered=f"data/{DATASET}/visibility_filtered.parquet",
        regions=region_outputs(DATASET),
        localization=localization_outputs(DATASET),
        tracking=tracking_outputs(DATASET),
        metrics=f"reports/{DATASET}/metrics.json",
        report=f"reports/{DATASET}/index.html",


# Partial targets, one per stage: `snakemake --cores 2 <stage>`.
rule render:
    localrule: True
    input:
        **dataset_inputs(DATASET),


rule features:
    localrule: True
    input:
        f"data/{DATASET}/features.parquet",


rule classes:
    localrule: True
    input:
        f"data/{DATASET}/classes.parquet",
        f"data/{DATASET}/visibility.parquet",
        f"data/{DATASET}/metrics/classes.json",
        [f"data/{DATASET}/metrics/classes_truth.json"] if is_preset(DATASET) else [],


rule poses:
    localrule: True
    input:
        f"data/{DATASET}/pairs.parquet",
        f"data/{DATASET}/poses.parquet",
        f"data/{DATASET}/metrics/poses.json",


rule filter:
    localrule: True
    input:
        f"data/{DATASET}/visibility_filtered.parquet",
        f"data/{DATASET}/filter_stats.parquet",
        f"data/{DATASET}/metrics/filtering.json",


rule regions:
    localrule: True
    input:
        region_outputs(DATASET),


rule localize:
    localrule: True
    input:
        f"data/{DATASET}/points.parquet",
        localization_outputs(DATASET),
        localize_metric_fragments(DATASET),


rule tracking:
    localrule: True
    input:
        tracking_outputs(DATASET),
        tracking_metric_fragments(DATASET),


rule report:
    localrule: True
    input:
        f"reports/{DATASET}/metrics.json",
        f"reports/{DATASET}/index.html",


# The simulator experiment of thesis ch. 8 (not part of `all`): `snakemake --cores 2 simulate`.
rule simulate:
    localrule: True
    input:
        "data/sim/decompositions.parquet",
        "reports/sim/tables.md",
        "reports/sim/metrics.json",
        "reports/sim/world.png",
        "reports/sim/index.html",
