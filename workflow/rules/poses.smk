# Stage "poses": pairwise motion, our rotation and translation fit (thesis §6.1), and the COLMAP
# cross-check on the same keypoints and matches. Pairs first (one job, threaded); then our fit
# and the COLMAP jobs (per image-graph component) run independently; a last job gathers
# poses.parquet and metrics.


rule poses_pairs:
    input:
        classes="data/{dataset}/classes.parquet",
        features="data/{dataset}/features.parquet",
        poses="data/{dataset}/poses.csv",
        camera="data/{dataset}/camera.yaml",
    output:
        pairs="data/{dataset}/pairs.parquet",
        summary="data/{dataset}/poses/pairs.json",
    params:
        pairs=config["poses"]["pairs"],
    threads: workflow.cores
    log:
        "data/{dataset}/logs/poses/pairs.log",
    benchmark:
        "data/{dataset}/benchmarks/poses/pairs.tsv"
    script:
        "../scripts/poses_pairs.py"


rule poses_ours:
    input:
        pairs="data/{dataset}/pairs.parquet",
        poses="data/{dataset}/poses.csv",
        camera="data/{dataset}/camera.yaml",
    output:
        poses="data/{dataset}/poses/ours.parquet",
        summary="data/{dataset}/poses/ours.json",
    params:
        rotation=config["poses"]["rotation"],
        translation=config["poses"]["translation"],
        seed=config["poses"]["seed"],
    log:
        "data/{dataset}/logs/poses/ours.log",
    benchmark:
        "data/{dataset}/benchmarks/poses/ours.tsv"
    script:
        "../scripts/poses_ours.py"


# Optional refinement of our fit (config poses.refine.enabled): bundle adjustment of our poses and
# the points of the pairs' inlier correspondences (pycolmap), written as the method ours_refined.
rule poses_refine:
    input:
        ours="data/{dataset}/poses/ours.parquet",
        pairs="data/{dataset}/pairs.parquet",
        features="data/{dataset}/features.parquet",
        poses="data/{dataset}/poses.csv",
        camera="data/{dataset}/camera.yaml",
    output:
        poses="data/{dataset}/poses/ours_refined.parquet",
        summary="data/{dataset}/poses/ours_refined.json",
    params:
        refine=config["poses"]["refine"],
    # One thread, as for the COLMAP mappers below (byte-identical reruns; Ceres is seeded by nothing).
    threads: 1
    log:
        "data/{dataset}/logs/poses/ours_refined.log",
    benchmark:
        "data/{dataset}/benchmarks/poses/ours_refined.tsv"
    script:
        "../scripts/poses_refine.py"


# The COLMAP cross-check, per connected component of the image graph (one per heading on room):
# one job writes the components and a database for each (a checkpoint: their count is known once
# the pairs are), then both mappers run per component, then one job per mapper gathers every
# model of every component into one table.
checkpoint poses_colmap_database:
    input:
        pairs="data/{dataset}/pairs.parquet",
        features="data/{dataset}/features.parquet",
        poses="data/{dataset}/poses.csv",
        camera="data/{dataset}/camera.yaml",
    output:
        components="data/{dataset}/colmap/components.json",
        databases=directory("data/{dataset}/colmap/databases"),
        summary="data/{dataset}/poses/colmap_database.json",
    params:
        colmap=config["poses"]["colmap"],
        seed=config["poses"]["seed"],
    log:
        "data/{dataset}/logs/poses/colmap_database.log",
    benchmark:
        "data/{dataset}/benchmarks/poses/colmap_database.tsv"
    script:
        "../scripts/poses_colmap_database.py"


rule poses_colmap_map:
    input:
        components="data/{dataset}/colmap/components.json",
        database="data/{dataset}/colmap/databases/{component}.db",
        images="data/{dataset}/images",
        poses="data/{dataset}/poses.csv",
    output:
        model=directory("data/{dataset}/colmap/{component}/{mapper}"),
        poses="data/{dataset}/poses/colmap_{mapper}/{component}.parquet",
        summary="data/{dataset}/poses/colmap_{mapper}/{component}.json",
    wildcard_constraints:
        mapper="incremental|global",
        component=r"\d+",
    params:
        options=lambda wildcards: config["poses"]["colmap"][wildcards.mapper],
        seed=config["poses"]["seed"],
    # One thread: COLMAP's mappers are not bit-reproducible on several (room-tiny, 2 threads:
    # the global mapper's camera centres differed by ~1e-12 m from run to run, and one run in four
    # of the incremental mapper gave another secondary model; at 1 thread every run was
    # identical). The per-component mapper jobs run side by side instead.
    threads: 1
    log:
        "data/{dataset}/logs/poses/colmap_{mapper}/{component}.log",
        colmap="data/{dataset}/logs/poses/colmap_{mapper}/{component}.colmap.log",
    benchmark:
        "data/{dataset}/benchmarks/poses/colmap_{mapper}/{component}.tsv"
    script:
        "../scripts/poses_colmap_map.py"


rule poses_colmap_merge:
    input:
        unpack(colmap_merge_inputs),
    output:
        poses="data/{dataset}/poses/colmap_{mapper}.parquet",
        summary="data/{dataset}/poses/colmap_{mapper}.json",
    wildcard_constraints:
        mapper="incremental|global",
    log:
        "data/{dataset}/logs/poses/colmap_{mapper}.log",
    script:
        "../scripts/poses_colmap_merge.py"


rule poses_gather:
    input:
        unpack(poses_gather_inputs),
    output:
        poses="data/{dataset}/poses.parquet",
        metrics="data/{dataset}/metrics/poses.json",
    log:
        "data/{dataset}/logs/poses/gather.log",
    benchmark:
        "data/{dataset}/benchmarks/poses/gather.tsv"
    script:
        "../scripts/poses_gather.py"
