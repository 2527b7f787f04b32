# Active rounds (traversability/active.py; config active:, none by default): round r's model
# learns from the train rows of the rounds before it (round 0: the config's spawns), then draws
# the spawns of the row "round{r}" of every train map and texture where it is least certain.
# Those rows are simulated, parsed, cropped and labelled like any row, and merged into
# training only (dataset.split_runs).


# the same splits as rule merge (seed and fraction): this round's model is validated on runs
# that the final model's validation holds too
rule round_dataset:
    input:
        labels=before(rules.label.output.labels),
        patches=before(rules.crop.output.patches),
    output:
        train=f"{ROUND}/dataset/train.parquet",
        val=f"{ROUND}/dataset/val.parquet",
        test=f"{ROUND}/dataset/test.parquet",
        evaluation=f"{ROUND}/dataset/evaluation.parquet",
        summary=f"{ROUND}/dataset/summary.json",
    log:
        robot_log("round_dataset", "round{round}"),
    benchmark:
        robot_benchmark("round_dataset", "round{round}")
    conda:
        "../envs/traversability.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    params:
        # its rows are the train maps' (rows_before): the other maps' roles would ask for rows it has not
        roles=canonical({m: r for m, r in map_roles().items() if r == "train"}),
        val_fraction=config["dataset"]["val_fraction"],
        seed=derive_seed(config["seed"], "split"),
    script:
        "../scripts/merge.py"


rule round_model:
    input:
        train=rules.round_dataset.output.train,
        val=rules.round_dataset.output.val,
        calibration=rules.calibrate.output.calibration,
        patches=before(rules.crop.output.patches),
    output:
        model=f"{ROUND}/model.pt",
        history=f"{ROUND}/model.history.csv",
    log:
        robot_log("round_model", "round{round}"),
    benchmark:
        robot_benchmark("round_model", "round{round}")
    conda:
        "../envs/traversability.yaml"
    threads: 2
    resources:
        mem_mb=3000,
        runtime=60,
    params:
        training=round_training(),
        threshold=threshold_spec,
    script:
        "../scripts/train.py"


rule round_spawns:
    input:
        model=rules.round_model.output.model,
        heightmap=rules.texture.output.heightmap,
    output:
        spawns=ROUND_SPAWNS,
    log:
        robot_log("round_spawns", f"round{{round}}/{TEXTURED}"),
    benchmark:
        robot_benchmark("round_spawns", f"round{{round}}/{TEXTURED}")
    conda:
        "../envs/traversability.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    params:
        spawn=round_spawn_spec,
    script:
        "../scripts/round_spawns.py"
