# Robustness: crafted patches walked in the simulator against the selected model.


rule robustness:
    input:
        model=rules.select.output.model,
        urdf=rules.robot.output.urdf,
    output:
        figures=f"{OWN}/robustness/figures.json",
        summary=f"{OWN}/robustness/summary.json",
    log:
        robot_log("robustness"),
    benchmark:
        robot_benchmark("robustness")
    conda:
        "../envs/traversability.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=30,
    params:
        robot=robot_spec,
        physics=physics(),
        dt=config["dataset"]["dt"],
        # the whole study, defaults included: a new default reruns it as a config change does
        study=canonical(study_config(config.get("robustness"))),
    script:
        "../scripts/robustness.py"
