# Dataset: parse trajectories (with advancement), crop patches, label, merge the splits.


rule parse:
    input:
        trajectories=rules.simulate.output.trajectories,
        runs=rules.simulate.output.runs,
        heightmap=rules.texture.output.heightmap,
    output:
        parsed="results/parsed/{map}-{texture}-{spawn}.parquet",
    params:
        dt=config["dataset"]["dt"],
        drop_first=config["dataset"]["drop_first"],
        border=config["dataset"]["border"],
        body=robot_body(config),
    log:
        rule_log("parse", "{map}-{texture}-{spawn}"),
    benchmark:
        rule_benchmark("parse", "{map}-{texture}-{spawn}")
    resources:
        mem_mb=1000,
        runtime=10,
    threads: 1
    conda:
        "../envs/traversability.yaml"
    script:
        "../scripts/parse.py"


rule crop:
    input:
        parsed=rules.parse.output.parsed,
        heightmap=rules.texture.output.heightmap,
        calibration=f"results/calibration/{ROBOT}.json",
    output:
        patches="results/patches/{map}-{texture}-{spawn}.npy",
    log:
        rule_log("crop", "{map}-{texture}-{spawn}"),
    benchmark:
        rule_benchmark("crop", "{map}-{texture}-{spawn}")
    resources:
        mem_mb=2000,
        runtime=10,
    threads: 1
    conda:
        "../envs/traversability.yaml"
    script:
        "../scripts/crop.py"


rule label:
    input:
        parsed=rules.parse.output.parsed,
        patches=rules.crop.output.patches,
    output:
        labels="results/labels/{map}-{texture}-{spawn}.parquet",
    params:
        threshold=config["dataset"]["threshold"],
    log:
        rule_log("label", "{map}-{texture}-{spawn}"),
    benchmark:
        rule_benchmark("label", "{map}-{texture}-{spawn}")
    resources:
        mem_mb=500,
        runtime=5,
    threads: 1
    conda:
        "../envs/traversability.yaml"
    script:
        "../scripts/label.py"


rule merge:
    input:
        labels=expand("results/labels/{tuple}.parquet", tuple=TUPLE_IDS),
        patches=expand("results/patches/{tuple}.npy", tuple=TUPLE_IDS),
    output:
        train="results/dataset/train.parquet",
        val="results/dataset/val.parquet",
        test="results/dataset/test.parquet",
        evaluation="results/dataset/evaluation.parquet",
        summary="results/dataset/summary.json",
    params:
        roles=map_roles(),
        val_fraction=config["dataset"]["val_fraction"],
        seed=derive_seed(config["seed"], "split"),
    log:
        rule_log("merge"),
    benchmark:
        rule_benchmark("merge")
    resources:
        mem_mb=1000,
        runtime=10,
    threads: 1
    conda:
        "../envs/traversability.yaml"
    script:
        "../scripts/merge.py"
