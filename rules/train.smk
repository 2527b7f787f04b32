# Training, evaluation, baselines and model selection.


rule train:
    input:
        train=rules.merge.output.train,
        val=rules.merge.output.val,
        calibration=CALIBRATION,
        patches=PATCHES,
    output:
        model=f"<results>/models/{MODEL}.pt",
        history=f"<results>/models/{MODEL}.history.csv",
    log:
        rule_log("train", MODEL),
    benchmark:
        rule_benchmark("train", MODEL)
    conda:
        "../envs/traversability.yaml"
    threads: 2
    resources:
        mem_mb=3000,
        runtime=240,
    params:
        training=training_settings,
        threshold=config["dataset"]["threshold"],
    script:
        "../scripts/train.py"


# the ensemble's file matches the train rule's pattern too: it is this rule's
ruleorder: ensemble > train


rule ensemble:
    input:
        members=per_model(rules.train.output.model, FINALS),
    output:
        model=rules.train.output.model.format(**ENSEMBLED[0]) if ENSEMBLE else "<results>/models/final/ensemble.pt",
    log:
        rule_log("ensemble"),
    benchmark:
        rule_benchmark("ensemble")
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
        metrics=f"<results>/metrics/{MODEL}.json",
        predictions=f"<results>/metrics/{MODEL}.predictions.parquet",
    log:
        rule_log("evaluate", MODEL),
    benchmark:
        rule_benchmark("evaluate", MODEL)
    conda:
        "../envs/traversability.yaml"
    threads: 2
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
        metrics="<results>/baselines/{baseline}.json",
    log:
        rule_log("baseline", "{baseline}"),
    benchmark:
        rule_benchmark("baseline", "{baseline}")
    conda:
        "../envs/traversability.yaml"
    threads: 2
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
        model="<results>/models/best.pt",
        selection="<results>/models/best.json",
    log:
        rule_log("select"),
    benchmark:
        rule_benchmark("select")
    conda:
        "../envs/traversability.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    script:
        "../scripts/select.py"
