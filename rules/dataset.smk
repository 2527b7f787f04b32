# Dataset: parse trajectories (with advancement), crop patches, label, merge the splits.


rule parse:
    input:
        trajectories=rules.simulate.output.trajectories,
        runs=rules.simulate.output.runs,
        heightmap=rules.texture.output.heightmap,
    output:
        parsed=f"<results>/parsed/{TUPLE}.parquet",
    log:
        rule_log("parse", TUPLE),
    benchmark:
        rule_benchmark("parse", TUPLE)
    conda:
        "../envs/traversability.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    params:
        dt=config["dataset"]["dt"],
        drop_first=config["dataset"]["drop_first"],
        border=config["dataset"]["border"],
        body=robot_body(config),
    script:
        "../scripts/parse.py"


rule crop:
    input:
        parsed=rules.parse.output.parsed,
        heightmap=rules.texture.output.heightmap,
        calibration=CALIBRATION,
    output:
        patches=f"<results>/patches/{TUPLE}.npy",
    log:
        rule_log("crop", TUPLE),
    benchmark:
        rule_benchmark("crop", TUPLE)
    conda:
        "../envs/traversability.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    script:
        "../scripts/crop.py"


# every patch file: an input of every rule whose job reads patches through a table's patch_file
PATCHES = per_tuple(rules.crop.output.patches)


rule label:
    input:
        parsed=rules.parse.output.parsed,
        patches=rules.crop.output.patches,
    output:
        labels=f"<results>/labels/{TUPLE}.parquet",
    log:
        rule_log("label", TUPLE),
    benchmark:
        rule_benchmark("label", TUPLE)
    conda:
        "../envs/traversability.yaml"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    params:
        threshold=config["dataset"]["threshold"],
    script:
        "../scripts/label.py"


rule merge:
    input:
        labels=per_tuple(rules.label.output.labels),
        patches=PATCHES,
    output:
        train="<results>/dataset/train.parquet",
        val="<results>/dataset/val.parquet",
        test="<results>/dataset/test.parquet",
        evaluation="<results>/dataset/evaluation.parquet",
        summary="<results>/dataset/summary.json",
    log:
        rule_log("merge"),
    benchmark:
        rule_benchmark("merge")
    conda:
        "../envs/traversability.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    params:
        roles=map_roles(),
        val_fraction=config["dataset"]["val_fraction"],
        seed=derive_seed(config["seed"], "split"),
    script:
        "../scripts/merge.py"
