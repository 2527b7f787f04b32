# Training and evaluation of the estimator.


rule train:
    input:
        train=rules.merge.output.train,
        val=rules.merge.output.val,
        calibration=f"results/calibration/{ROBOT}.json",
    output:
        model="results/models/{arch}-{task}-{seed}.pt",
        history="results/models/{arch}-{task}-{seed}.history.csv",
    params:
        training=lambda wc: canonical({
            **TRAINING,
            "architecture": wc.arch,
            "task": wc.task,
            "seed": int(wc.seed),
        }),
        threshold=config["dataset"]["threshold"],
    log:
        rule_log("train", "{arch}-{task}-{seed}"),
    benchmark:
        rule_benchmark("train", "{arch}-{task}-{seed}")
    resources:
        mem_mb=3000,
        runtime=120,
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
        metrics="results/metrics/{arch}-{task}-{seed}.json",
        predictions="results/metrics/{arch}-{task}-{seed}.predictions.parquet",
    log:
        rule_log("evaluate", "{arch}-{task}-{seed}"),
    benchmark:
        rule_benchmark("evaluate", "{arch}-{task}-{seed}")
    resources:
        mem_mb=2000,
        runtime=30,
    threads: 2
    conda:
        "../envs/traversability.yaml"
    script:
        "../scripts/evaluate.py"
