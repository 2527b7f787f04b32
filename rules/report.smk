# The self-contained HTML report of the whole run.


# The wildcards of every job upstream of the report, per rule: the report tabulates their
# benchmark files, so these are its inputs (its own benchmark, written after it, is not).
UPSTREAM_JOBS = {
    "terrain": MAP_ROWS,
    "texture": TEXTURE_ROWS,
    "robot": [dict(robot=ROBOT)],
    "calibrate": [dict(robot=ROBOT)],
    "threshold": [{}],
    "spawns": TUPLE_ROWS,
    "simulate": TUPLE_ROWS,
    "parse": TUPLE_ROWS,
    "crop": TUPLE_ROWS,
    "label": TUPLE_ROWS,
    "merge": [{}],
    "train": MODEL_ROWS,
    "ensemble": [{}] if ENSEMBLE else [],
    "evaluate": EVALUATED_ROWS,
    "baseline": [dict(baseline=b) for b in SELECTION["baselines"]],
    "select": [{}],
    "travmap": [dict(map=m) for m in config["travmap"]["maps"]],
    "interpret": [{}],
    "robustness": [{}],
    "repeatability": [{}],
}
_benchmarked = {r.name for r in workflow.rules if r.benchmark} - {"report"}
if set(UPSTREAM_JOBS) != _benchmarked:
    sys.exit(
        f"rules/report.smk: UPSTREAM_JOBS names {sorted(UPSTREAM_JOBS)}, "
        f"the rules with a benchmark are {sorted(_benchmarked)}"
    )
BENCHMARKS = [
    (getattr(rules, name).benchmark.format(**row), name) for name, rows in UPSTREAM_JOBS.items() for row in rows
]


rule report:
    input:
        maps=list(HEIGHTMAPS.values()),
        calibration=CALIBRATION,
        runs=per_tuple(rules.simulate.output.runs),
        labels=per_tuple(rules.label.output.labels),
        patches=PATCHES,
        summary=rules.merge.output.summary,
        selection=rules.select.output.selection,
        histories=per_model(rules.train.output.history),
        metrics=per_model(rules.evaluate.output.metrics, EVALUATED_ROWS),
        predictions=per_model(rules.evaluate.output.predictions, EVALUATED_ROWS),
        baselines=expand(rules.baseline.output.metrics, baseline=SELECTION["baselines"]),
        travmaps=expand(rules.travmap.output.travmap, map=config["travmap"]["maps"]),
        interpret=rules.interpret.output.figures,
        threshold=rules.threshold.output.figures,
        threshold_result=rules.threshold.output.result,
        robustness=rules.robustness.output.figures,
        robustness_summary=rules.robustness.output.summary,
        repeatability=rules.repeatability.output.repeats,
        example_parsed=rules.parse.output.parsed.format(**EXAMPLE),
        example_labels=rules.label.output.labels.format(**EXAMPLE),
        example_spawns=rules.spawns.output.spawns.format(**EXAMPLE),
        example_map=rules.texture.output.heightmap.format(**EXAMPLE),
        benchmarks=[path for path, _ in BENCHMARKS],
    output:
        report="<results>/report.html",
    log:
        rule_log("report"),
    benchmark:
        rule_benchmark("report")
    conda:
        "../envs/traversability.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    params:
        threshold=config["dataset"]["threshold"],
        dt=config["dataset"]["dt"],
        roles=map_roles(),
        paths=canonical(config["travmap"]["paths"]),
        # the rule of each benchmark file, in the order of input.benchmarks
        benchmark_rules=[name for _, name in BENCHMARKS],
        # the training budget of each stage, which the model-selection tables name
        budgets={stage: training_budget(stage) for stage in ("final", "selection")},
    script:
        "../scripts/report.py"
