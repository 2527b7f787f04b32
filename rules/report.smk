# Traversability maps over whole terrains, and the self-contained HTML report.


rule travmap:
    input:
        model=rules.select.output.model,
        heightmap="results/maps/{map}.npz",
    output:
        travmap="results/travmaps/{map}.npz",
        figure="results/travmaps/{map}.png",
    params:
        headings=config["travmap"]["headings"],
        stride=config["travmap"]["stride"],
        free_headings=config["travmap"]["free_headings"],
        free_stride=config["travmap"]["free_stride"],
        precision=config["travmap"]["precision"],
        compile=config["travmap"]["compile"],
    log:
        rule_log("travmap", "{map}"),
    benchmark:
        rule_benchmark("travmap", "{map}")
    resources:
        mem_mb=2000,
        runtime=30,
    threads: 2
    conda:
        "../envs/traversability.yaml"
    script:
        "../scripts/travmap.py"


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


rule interpret:
    input:
        model=rules.select.output.model,
        train=rules.merge.output.train,
        test=rules.merge.output.test,
    output:
        figures="results/interpret/figures.json",
    params:
        sample=config["report"]["interpret_sample"],
        clusters=config["report"]["clusters"],
        seed=derive_seed(config["seed"], "interpret"),
    log:
        rule_log("interpret"),
    benchmark:
        rule_benchmark("interpret")
    resources:
        mem_mb=3000,
        runtime=30,
    threads: 2
    conda:
        "../envs/traversability.yaml"
    script:
        "../scripts/interpret.py"


rule robustness:
    input:
        model=rules.select.output.model,
        urdf=f"results/robot/{ROBOT}.urdf",
    output:
        figures="results/robustness/figures.json",
        summary="results/robustness/summary.json",
    params:
        body=robot_body(config),
        gait=gait(),
        physics=physics(),
        dt=config["dataset"]["dt"],
        # the whole study, defaults included: a new default reruns it as a config change does
        study=canonical(study_config(config.get("robustness"))),
    log:
        rule_log("robustness"),
    benchmark:
        rule_benchmark("robustness")
    resources:
        mem_mb=2000,
        runtime=30,
    threads: 1
    conda:
        "../envs/traversability.yaml"
    script:
        "../scripts/robustness.py"


rule repeatability:
    input:
        splits=[rules.merge.output[s] for s in ("val", "test", "evaluation")],
        parsed=expand("results/parsed/{tuple}.parquet", tuple=TUPLE_IDS),
        runs=expand("results/runs/{tuple}.runs.parquet", tuple=TUPLE_IDS),
        maps=sorted({f"results/maps/{m}-{t}.npz" for m, t, _ in TUPLES}),
        urdf=f"results/robot/{ROBOT}.urdf",
    output:
        repeats="results/repeatability/repeats.parquet",
    params:
        starts=config["repeatability"]["starts"],
        poses=config["repeatability"]["poses"],
        held_out_poses=config["repeatability"]["held_out_poses"],
        repeats=config["repeatability"]["repeats"],
        jitter=config["repeatability"]["jitter"],
        yaw_jitter=config["repeatability"]["yaw_jitter"],
        robot=canonical({**config["robot"], "gait": config["robot"].get("gait", {})}),
        physics=physics(),
        dt=config["dataset"]["dt"],
        drop_first=config["dataset"]["drop_first"],
        seed=derive_seed(config["seed"], "repeatability"),
    log:
        rule_log("repeatability"),
    benchmark:
        rule_benchmark("repeatability")
    resources:
        mem_mb=3000,
        runtime=30,
    threads: 2
    conda:
        "../envs/traversability.yaml"
    script:
        "../scripts/repeatability.py"
