# Robustness: crafted patches walked in the simulator against the selected model.


rule robustness:
    input:
        model=rules.select.output.model,
        urdf=URDF,
    output:
        figures="<results>/robustness/figures.json",
        summary="<results>/robustness/summary.json",
    log:
        rule_log("robustness"),
    benchmark:
        rule_benchmark("robustness")
    conda:
        "../envs/traversability.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=30,
    params:
        body=robot_body(config),
        gait=gait(),
        physics=physics(),
        dt=config["dataset"]["dt"],
        # the whole study, defaults included: a new default reruns it as a config change does
        study=canonical(study_config(config.get("robustness"))),
    script:
        "../scripts/robustness.py"
