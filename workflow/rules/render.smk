# Stage "render": a synthetic dataset (images, poses.csv, camera.yaml) and its ground truth.


rule render_dataset:
    output:
        images=directory("data/{dataset}/images"),
        poses="data/{dataset}/poses.csv",
        camera="data/{dataset}/camera.yaml",
        scene="data/{dataset}/gt/scene.json",
        cameras="data/{dataset}/gt/cameras.parquet",
    wildcard_constraints:
        dataset="|".join(re.escape(p) for p in PRESETS) or "^$",
    params:
        preset=lambda w: PRESETS[w.dataset],
    threads: workflow.cores
    log:
        "data/{dataset}/logs/render.log",
    benchmark:
        "data/{dataset}/benchmarks/render.tsv"
    script:
        "../scripts/render.py"
