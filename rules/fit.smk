# The fit of a robot's physics to its recorded runs (config reference_runs:; none - no job):
# the recorded runs read per map, CMA-ES rounds whose candidates are parallel jobs (round r's
# proposal reads round r-1's state and scores), the fitted robot's entry, and every recorded
# run driven again in full before and after the fit. Files under <results>/fit/{robot}/.
wildcard_constraints:
    round=r"\d+",
    candidate=r"\d+",
    when=r"before|after",


rule fit_reference:
    input:
        poses=poses_files,
        heightmap=rules.terrain.output.heightmap,
    output:
        reference=f"{FITS}/reference/{{map}}.parquet",
    log:
        robot_log("fit_reference", "{map}"),
    benchmark:
        robot_benchmark("fit_reference", "{map}")
    conda:
        "../envs/traversability.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    params:
        topic=lambda wc: REFERENCE[wc.robot]["runs"][wc.map].get("topic"),
        crs=lambda wc: REFERENCE[wc.robot]["runs"][wc.map].get("crs"),
        row_period=lambda wc: REFERENCE[wc.robot]["runs"][wc.map].get("row_period"),
    script:
        "../scripts/fit_reference.py"


rule fit_propose:
    input:
        unpack(round_inputs),
    output:
        state=f"{FITS}/round{{round}}/state.pkl",
        candidates=f"{FITS}/round{{round}}/candidates.json",
    log:
        robot_log("fit_propose", "round{round}"),
    benchmark:
        robot_benchmark("fit_propose", "round{round}")
    conda:
        "../envs/traversability.yaml"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    params:
        parameters=lambda wc: canonical(fit_spec(wc.robot)["parameters"]),
        settings=lambda wc: canonical(fitting.fit_settings(reference_spec(wc.robot))),
        robot=robot_spec,
    script:
        "../scripts/fit_propose.py"


rule fit_candidate:
    input:
        candidates=rules.fit_propose.output.candidates,
        heightmaps=fit_maps_of(rules.terrain.output.heightmap),
        references=fit_maps_of(rules.fit_reference.output.reference),
    output:
        score=f"{FITS}/round{{round}}/candidate{{candidate}}.json",
    log:
        robot_log("fit_candidate", "round{round}/candidate{candidate}"),
    benchmark:
        robot_benchmark("fit_candidate", "round{round}/candidate{candidate}")
    conda:
        "../envs/traversability.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=30,
    params:
        robot=robot_spec,
        maps=lambda wc: fit_spec(wc.robot)["maps"],
        physics=physics(),
        label=label_spec,
        runs=lambda wc: fit_spec(wc.robot)["runs_per_map"],
        max_time=lambda wc: fit_spec(wc.robot)["max_time"],
        seed=lambda wc: derive_seed(config["seed"], "fit", wc.robot),
        weights=lambda wc: fitting.weights_of(fit_spec(wc.robot).get("weights")),
    script:
        "../scripts/fit_candidate.py"


rule fit_finish:
    input:
        state=lambda wc: rules.fit_propose.output.state.format(robot=wc.robot, round=last_round(wc.robot)),
        rounds=lambda wc: [
            rules.fit_candidate.output.score.format(robot=wc.robot, round=r, candidate=c)
            for r in range(fit_spec(wc.robot)["rounds"])
            for c in range(fit_spec(wc.robot)["population"])
        ],
    output:
        result=f"{FITS}/fit.json",
        robot=f"{FITS}/robot.yaml",
    log:
        robot_log("fit_finish"),
    benchmark:
        robot_benchmark("fit_finish")
    conda:
        "../envs/traversability.yaml"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    params:
        parameters=lambda wc: canonical(fit_spec(wc.robot)["parameters"]),
        population=lambda wc: fit_spec(wc.robot)["population"],
        robot=robot_spec,
        name=lambda wc: fitting.fitted_name(wc.robot, reference_spec(wc.robot)),
    script:
        "../scripts/fit_finish.py"


rule fit_evaluate:
    input:
        heightmap=rules.terrain.output.heightmap,
        reference=rules.fit_reference.output.reference,
        fitted=lambda wc: rules.fit_finish.output.robot.format(robot=wc.robot) if wc.when == "after" else [],
    output:
        simulated=f"{FITS}/{{when}}/{{map}}.parquet",
        summary=f"{FITS}/{{when}}/{{map}}.json",
    log:
        robot_log("fit_evaluate", "{when}/{map}"),
    benchmark:
        robot_benchmark("fit_evaluate", "{when}/{map}")
    conda:
        "../envs/traversability.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=60,
    params:
        robot=robot_spec,
        physics=physics(),
        label=label_spec,
        runs=lambda wc: fit_spec(wc.robot)["evaluation_runs"],
        seed=lambda wc: derive_seed(config["seed"], "fit_evaluate", wc.robot),
    script:
        "../scripts/fit_evaluate.py"


rule fit_summary:
    input:
        result=rules.fit_finish.output.result,
        references=per_reference_map(rules.fit_reference.output.reference),
        before=per_reference_map(rules.fit_evaluate.output.simulated, when="before"),
        after=per_reference_map(rules.fit_evaluate.output.simulated, when="after"),
    output:
        summary=f"{FITS}/summary.json",
    log:
        robot_log("fit_summary"),
    benchmark:
        robot_benchmark("fit_summary")
    conda:
        "../envs/traversability.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    params:
        maps=lambda wc: list(REFERENCE[wc.robot]["runs"]),
        fit_maps=lambda wc: fit_spec(wc.robot)["maps"],
        label=label_spec,
    script:
        "../scripts/fit_summary.py"


# the rows of every fit job (the report's benchmark table) and every fit's summary
FITTED = list(REFERENCE)
FIT_REFERENCE_ROWS = [dict(robot=r, map=m) for r in FITTED for m in REFERENCE[r]["runs"]]
FIT_ROUND_ROWS = [dict(robot=r, round=i) for r in FITTED for i in range(fit_spec(r)["rounds"])]
FIT_CANDIDATE_ROWS = [
    dict(robot=r, round=i, candidate=c)
    for r in FITTED
    for i in range(fit_spec(r)["rounds"])
    for c in range(fit_spec(r)["population"])
]
FIT_EVALUATE_ROWS = [dict(when=w, **row) for w in ("before", "after") for row in FIT_REFERENCE_ROWS]
FIT_SUMMARIES = expand(rules.fit_summary.output.summary, robot=FITTED)
