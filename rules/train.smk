# Training, evaluation, baselines and model selection.


rule train:
    input:
        train=rules.merge.output.train,
        val=rules.merge.output.val,
        calibration=rules.calibrate.output.calibration,
        patches=PATCHES,
    output:
        model=f"{OWN}/models/{MODEL}.pt",
        history=f"{OWN}/models/{MODEL}.history.csv",
    log:
        robot_log("train", MODEL),
    benchmark:
        robot_benchmark("train", MODEL)
    conda:
        "../envs/traversability.yaml"
    # train_threads: one, but two for the final model where the CPU trains it in float32;
    # --set-threads train=N on a bigger machine or with a larger network
    threads: train_threads
    resources:
        mem_mb=3000,
        runtime=240,
    params:
        training=training_settings,
        threshold=threshold_spec,
    script:
        "../scripts/train.py"


# the ensemble's file matches the train rule's pattern too: it is this rule's
ruleorder: ensemble > train


rule ensemble:
    input:
        members=per_model(rules.train.output.model, FINALS),
    output:
        model=(
            rules.train.output.model.format(robot="{robot}", **ENSEMBLED[0])
            if ENSEMBLE
            else f"{OWN}/models/final/ensemble.pt"
        ),
    log:
        robot_log("ensemble"),
    benchmark:
        robot_benchmark("ensemble")
    conda:
        "../envs/traversability.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    params:
        mirror=bool(ENSEMBLE and ENSEMBLE["mirror"]),
    script:
        "../scripts/ensemble.py"


rule evaluate:
    input:
        model=rules.train.output.model,
        val=rules.merge.output.val,
        test=rules.merge.output.test,
        evaluation=rules.merge.output.evaluation,
        patches=PATCHES,
    output:
        metrics=f"{OWN}/metrics/{MODEL}.json",
        predictions=f"{OWN}/metrics/{MODEL}.predictions.parquet",
    log:
        robot_log("evaluate", MODEL),
    benchmark:
        robot_benchmark("evaluate", MODEL)
    conda:
        "../envs/traversability.yaml"
    threads: evaluate_threads
    resources:
        mem_mb=2000,
        runtime=30,
    script:
        "../scripts/evaluate.py"


rule baseline:
    input:
        train=rules.merge.output.train,
        val=rules.merge.output.val,
        test=rules.merge.output.test,
        evaluation=rules.merge.output.evaluation,
        patches=PATCHES,
    output:
        metrics=f"{OWN}/baselines/{{baseline}}.json",
    log:
        robot_log("baseline", "{baseline}"),
    benchmark:
        robot_benchmark("baseline", "{baseline}")
    conda:
        "../envs/traversability.yaml"
    # one: the baselines run beside the walks (their scores do not depend on the threads)
    threads: 1
    resources:
        mem_mb=3000,
        runtime=60,
    params:
        samples=SELECTION["baseline_samples"],
        seed=derive_seed(config["seed"], "baseline"),
    script:
        "../scripts/baseline.py"


rule select:
    input:
        metrics=per_model(rules.evaluate.output.metrics, CLASSIFIER_ROWS),
        models=per_model(rules.train.output.model, CLASSIFIER_ROWS),
    output:
        model=f"{OWN}/models/best.pt",
        selection=f"{OWN}/models/best.json",
    log:
        robot_log("select"),
    benchmark:
        robot_benchmark("select")
    conda:
        "../envs/traversability.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    params:
        validation_maps=VALIDATION_MAPS,
    script:
        "../scripts/select.py"
