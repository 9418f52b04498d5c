# Stage "features": OpenCV SIFT on every image, in chunks of images, gathered into one table.


rule features_chunk:
    input:
        **dataset_inputs("{dataset}"),
    output:
        temp("data/{dataset}/features/chunk_{chunk}.parquet"),
    params:
        sift=config["features"]["sift"],
        chunks=config["features"]["chunks"],
    log:
        "data/{dataset}/logs/features/chunk_{chunk}.log",
    benchmark:
        "data/{dataset}/benchmarks/features/chunk_{chunk}.tsv"
    script:
        "../scripts/features_chunk.py"


rule features_gather:
    input:
        chunks=expand(
            "data/{{dataset}}/features/chunk_{chunk}.parquet",
            chunk=range(config["features"]["chunks"]),
        ),
        poses="data/{dataset}/poses.csv",
    output:
        "data/{dataset}/features.parquet",
    params:
        sift=config["features"]["sift"],
    log:
        "data/{dataset}/logs/features/gather.log",
    benchmark:
        "data/{dataset}/benchmarks/features/gather.tsv"
    script:
        "../scripts/features_gather.py"
