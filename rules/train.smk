# Training, evaluation, baselines and model selection.


rule train:
    input:
        train=rules.merge.output.train,
        val=rules.merge.output.val,
        calibration=f"results/calibration/{ROBOT}.json",
    output:
        model="results/models/{stage}/{arch}-{task}-{seed}.pt",
        history="results/models/{stage}/{arch}-{task}-{seed}.history.csv",
    params:
        training=training_settings,
        threshold=config["dataset"]["threshold"],
    log:
        rule_log("train", "{stage}/{arch}-{task}-{seed}"),
    benchmark:
        rule_benchmark("train", "{stage}/{arch}-{task}-{seed}")
    resources:
        mem_mb=3000,
        runtime=240,
    threads: 2
    conda:
        "../envs/traversability.yaml"
    script:
        "../scripts/train.py"


rule evaluate:
    input:
        model=rules.train.output.model,
        val=rules.merge.output.val,
        test=rules.merge.output.test,
        evaluation=rules.merge.output.evaluation,
    output:
        metrics="results/metrics/{stage}/{arch}-{task}-{seed}.json",
        predictions="results/metrics/{stage}/{arch}-{task}-{seed}.predictions.parquet",
    log:
        rule_log("evaluate", "{stage}/{arch}-{task}-{seed}"),
    benchmark:
        rule_benchmark("evaluate", "{stage}/{arch}-{task}-{seed}")
    resources:
        mem_mb=2000,
        runtime=30,
    threads: 2
    conda:
        "../envs/traversability.yaml"
    script:
        "../scripts/evaluate.py"


rule baseline:
    input:
        train=rules.merge.output.train,
        val=rules.merge.output.val,
        test=rules.merge.output.test,
        evaluation=rules.merge.output.evaluation,
    output:
        metrics="results/baselines/{baseline}.json",
    params:
        samples=SELECTION["baseline_samples"],
        seed=derive_seed(config["seed"], "baseline"),
    log:
        rule_log("baseline", "{baseline}"),
    benchmark:
        rule_benchmark("baseline", "{baseline}")
    resources:
        mem_mb=3000,
        runtime=60,
    threads: 2
    conda:
        "../envs/traversability.yaml"
    script:
        "../scripts/baseline.py"


rule select:
    input:
        metrics=expand("results/metrics/{model}.json", model=CLASSIFIERS),
        models=expand("results/models/{model}.pt", model=CLASSIFIERS),
    output:
        model="results/models/best.pt",
        selection="results/models/best.json",
    log:
        rule_log("select"),
    benchmark:
        rule_benchmark("select")
    resources:
        mem_mb=1000,
        runtime=5,
    threads: 1
    conda:
        "../envs/traversability.yaml"
    script:
        "../scripts/select.py"
