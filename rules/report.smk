# The self-contained HTML report of the whole run.


rule report:
    input:
        maps=expand("results/maps/{map}.npz", map=config["maps"]),
        calibration=f"results/calibration/{ROBOT}.json",
        runs=expand("results/runs/{tuple}.runs.parquet", tuple=TUPLE_IDS),
        labels=expand("results/labels/{tuple}.parquet", tuple=TUPLE_IDS),
        summary=rules.merge.output.summary,
        selection=rules.select.output.selection,
        histories=expand("results/models/{model}.history.csv", model=MODELS),
        metrics=expand("results/metrics/{model}.json", model=MODELS),
        predictions=expand("results/metrics/{model}.predictions.parquet", model=MODELS),
        baselines=expand("results/baselines/{baseline}.json", baseline=SELECTION["baselines"]),
        travmaps=expand("results/travmaps/{map}.npz", map=config["travmap"]["maps"]),
        interpret="results/interpret/figures.json",
        threshold="results/threshold/figures.json",
        threshold_result="results/threshold/threshold.json",
        robustness="results/robustness/figures.json",
        robustness_summary="results/robustness/summary.json",
        repeatability="results/repeatability/repeats.parquet",
        example_parsed=f"results/parsed/{EXAMPLE}.parquet",
        example_labels=f"results/labels/{EXAMPLE}.parquet",
        example_spawns=f"results/spawns/{EXAMPLE}.parquet",
        example_map=f"results/maps/{EXAMPLE_MAP}.npz",
    output:
        report="results/report.html",
    params:
        threshold=config["dataset"]["threshold"],
        dt=config["dataset"]["dt"],
        roles=map_roles(),
        paths=canonical(config["travmap"]["paths"]),
        benchmarks="results/benchmarks",
    log:
        rule_log("report"),
    benchmark:
        rule_benchmark("report")
    resources:
        mem_mb=2000,
        runtime=10,
    threads: 1
    conda:
        "../envs/traversability.yaml"
    script:
        "../scripts/report.py"
