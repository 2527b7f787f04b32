# Robustness: crafted patches walked in the simulator (once, no model), then scored by the
# selected model: a new model reruns only the scoring.


rule robustness_walks:
    input:
        calibration=rules.calibrate.output.calibration,
        urdf=rules.robot.output.urdf,
    output:
        walks=f"{OWN}/robustness/walks.npz",
    log:
        robot_log("robustness_walks"),
    benchmark:
        robot_benchmark("robustness_walks")
    conda:
        "../envs/traversability.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=30,
    params:
        robot=robot_spec,
        physics=physics(),
        dt=config["dataset"]["dt"],
        # the whole study, defaults included: a new default reruns it as a config change does
        study=canonical(study_config(config.get("robustness"))),
    script:
        "../scripts/robustness_walks.py"


rule robustness:
    input:
        model=rules.select.output.model,
        walks=rules.robustness_walks.output.walks,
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
        runtime=10,
    script:
        "../scripts/robustness.py"
