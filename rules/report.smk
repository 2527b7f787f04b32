# The self-contained HTML report of the whole run.


# The wildcards of every job upstream of the report, per rule: the report tabulates their
# benchmark files, so these are its inputs (its own benchmark, written after it, is not).
UPSTREAM_JOBS = {
    "terrain": MAP_ROWS,
    "gallery": [{}],
    "texture": TEXTURE_ROWS,
    "spawns": SPAWN_ROWS,
    # the rules below run once per robot
    "robot": ROBOT_ROWS,
    "calibrate": ROBOT_ROWS,
    "threshold": ROBOT_ROWS,
    "card": ROBOT_ROWS,
    "simulate": per_robot(TUPLE_ROWS),
    "parse": per_robot(TUPLE_ROWS),
    "crop": per_robot(TUPLE_ROWS),
    "label": per_robot(TUPLE_ROWS),
    "merge": ROBOT_ROWS,
    "round_dataset": per_robot([dict(round=r) for r in ROUNDS]),
    "round_model": per_robot([dict(round=r) for r in ROUNDS]),
    "round_spawns": per_robot([dict(round=r, **row) for r in ROUNDS for row in TEXTURE_ROWS if is_train(row["map"])]),
    "train": per_robot(MODEL_ROWS),
    "ensemble": ROBOT_ROWS if ENSEMBLE else [],
    "evaluate": per_robot(EVALUATED_ROWS),
    "baseline": per_robot([dict(baseline=b) for b in SELECTION["baselines"]]),
    "select": ROBOT_ROWS,
    "travmap": per_robot([dict(map=m) for m in config["travmap"]["maps"]]),
    "interpret": ROBOT_ROWS,
    "robustness_walks": ROBOT_ROWS,
    "robustness": ROBOT_ROWS,
    "repeat_map": per_robot(HELD_OUT_ROWS),
    "repeat_val": ROBOT_ROWS,
    "repeatability": ROBOT_ROWS,
    "error_analysis": ROBOT_ROWS,
    # the fits of reference_runs: (none by default)
    "fit_reference": FIT_REFERENCE_ROWS,
    "fit_propose": FIT_ROUND_ROWS,
    "fit_candidate": FIT_CANDIDATE_ROWS,
    "fit_finish": [dict(robot=r) for r in FITTED],
    "fit_evaluate": FIT_EVALUATE_ROWS,
    "fit_summary": [dict(robot=r) for r in FITTED],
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
# each job's log, in the order of BENCHMARKS: its last line holds the job's peak memory as the
# kernel counts it (traversability.workflow.run_script)
JOB_LOGS = [getattr(rules, name).log[0].format(**row) for name, rows in UPSTREAM_JOBS.items() for row in rows]


rule report:
    input:
        maps=list(HEIGHTMAPS.values()),
        gallery=rules.gallery.output.figures,
        calibration=primary(rules.calibrate.output.calibration),
        runs=per_tuple(rules.simulate.output.runs, PRIMARY),
        labels=per_tuple(rules.label.output.labels, PRIMARY),
        patches=per_tuple(rules.crop.output.patches, PRIMARY),
        summary=primary(rules.merge.output.summary),
        selection=primary(rules.select.output.selection),
        histories=per_model(rules.train.output.history, robot=PRIMARY),
        metrics=per_model(rules.evaluate.output.metrics, EVALUATED_ROWS, robot=PRIMARY),
        predictions=per_model(rules.evaluate.output.predictions, EVALUATED_ROWS, robot=PRIMARY),
        baselines=expand(rules.baseline.output.metrics, baseline=SELECTION["baselines"], robot=PRIMARY),
        travmaps=expand(rules.travmap.output.travmap, map=config["travmap"]["maps"], robot=PRIMARY),
        interpret=primary(rules.interpret.output.figures),
        threshold=primary(rules.threshold.output.figures),
        threshold_result=primary(rules.threshold.output.result),
        robustness=primary(rules.robustness.output.figures),
        robustness_summary=primary(rules.robustness.output.summary),
        repeatability=primary(rules.repeatability.output.repeats),
        errors=primary(rules.error_analysis.output.summary),
        error_figures=primary(rules.error_analysis.output.figures),
        example_parsed=rules.parse.output.parsed.format(robot=PRIMARY, **EXAMPLE),
        example_labels=rules.label.output.labels.format(robot=PRIMARY, **EXAMPLE),
        example_spawns=rules.spawns.output.spawns.format(**EXAMPLE),
        example_map=rules.texture.output.heightmap.format(**EXAMPLE),
        # every robot's card; with several robots, what the comparison of them needs
        cards=expand(rules.card.output.card, robot=ROBOT_NAMES),
        # a section per fit of reference_runs: (none by default)
        fits=FIT_SUMMARIES,
        robot_summaries=compared(rules.merge.output.summary),
        robot_metrics=compared(per_model(rules.evaluate.output.metrics, ENSEMBLED or [FINAL])[0]),
        robot_repeats=compared(rules.repeatability.output.repeats),
        robot_travmaps=(compared(rules.travmap.output.travmap.replace("{map}", COMPARED_MAP)) if COMPARED_MAP else []),
        benchmarks=[path for path, _ in BENCHMARKS],
        job_logs=JOB_LOGS,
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
        threshold=threshold_spec(SimpleNamespace(robot=PRIMARY)),
        dt=config["dataset"]["dt"],
        roles=map_roles(),
        robots=ROBOT_NAMES,
        compare_map=COMPARED_MAP,
        paths=canonical(config["travmap"]["paths"]),
        # the rule of each benchmark file, in the order of input.benchmarks
        benchmark_rules=[name for _, name in BENCHMARKS],
        # the training budget of each stage, which the model-selection tables name
        budgets={stage: training_budget(stage) for stage in ("final", "selection")},
    script:
        "../scripts/report.py"
