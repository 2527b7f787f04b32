# Dataset: parse trajectories (with advancement), crop patches, label, merge the splits; per robot.


rule parse:
    input:
        trajectories=rules.simulate.output.trajectories,
        runs=rules.simulate.output.runs,
        heightmap=rules.texture.output.heightmap,
        calibration=rules.calibrate.output.calibration,
    output:
        parsed=f"{OWN}/parsed/{TUPLE}.parquet",
    log:
        robot_log("parse", TUPLE),
    benchmark:
        robot_benchmark("parse", TUPLE)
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
    script:
        "../scripts/parse.py"


rule crop:
    input:
        parsed=rules.parse.output.parsed,
        heightmap=rules.texture.output.heightmap,
        calibration=rules.calibrate.output.calibration,
    output:
        patches=f"{OWN}/patches/{TUPLE}.npy",
    log:
        robot_log("crop", TUPLE),
    benchmark:
        robot_benchmark("crop", TUPLE)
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
        calibration=rules.calibrate.output.calibration,
    output:
        labels=f"{OWN}/labels/{TUPLE}.parquet",
    log:
        robot_log("label", TUPLE),
    benchmark:
        robot_benchmark("label", TUPLE)
    conda:
        "../envs/traversability.yaml"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    params:
        threshold=threshold_spec,
    script:
        "../scripts/label.py"


rule merge:
    input:
        labels=per_tuple(rules.label.output.labels),
        patches=PATCHES,
    output:
        train=f"{OWN}/dataset/train.parquet",
        val=f"{OWN}/dataset/val.parquet",
        test=f"{OWN}/dataset/test.parquet",
        evaluation=f"{OWN}/dataset/evaluation.parquet",
        summary=f"{OWN}/dataset/summary.json",
    log:
        robot_log("merge"),
    benchmark:
        robot_benchmark("merge")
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
