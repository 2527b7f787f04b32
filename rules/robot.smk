# Robot: the URDF model, its flat-ground calibration (patch geometry) and the label threshold's check
# against a bump and a slope.


rule robot:
    output:
        urdf="<results>/robot/{robot}.urdf",
    log:
        rule_log("robot", "{robot}"),
    benchmark:
        rule_benchmark("robot", "{robot}")
    conda:
        "../envs/traversability.yaml"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    params:
        body=robot_body(config),
    script:
        "../scripts/robot.py"


URDF = rules.robot.output.urdf.format(robot=ROBOT)


rule calibrate:
    input:
        urdf=rules.robot.output.urdf,
    output:
        calibration="<results>/calibration/{robot}.json",
    log:
        rule_log("calibrate", "{robot}"),
    benchmark:
        rule_benchmark("calibrate", "{robot}")
    conda:
        "../envs/traversability.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=30,
    params:
        body=robot_body(config),
        gait=gait(),
        physics=physics(),
        calibration=canonical(config["calibration"]),
        dt=config["dataset"]["dt"],
        drop_first=config["dataset"]["drop_first"],
        resolution=config["terrain"]["resolution"],
    script:
        "../scripts/calibrate.py"


CALIBRATION = rules.calibrate.output.calibration.format(robot=ROBOT)


rule threshold:
    input:
        obstacle=HEIGHTMAPS[config["threshold_calibration"]["obstacle"]],
        slope=HEIGHTMAPS[config["threshold_calibration"]["slope"]],
        urdf=URDF,
    output:
        result="<results>/threshold/threshold.json",
        figures="<results>/threshold/figures.json",
    log:
        rule_log("threshold"),
    benchmark:
        rule_benchmark("threshold")
    conda:
        "../envs/traversability.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    params:
        body=robot_body(config),
        gait=gait(),
        physics=physics(),
        dt=config["dataset"]["dt"],
        threshold=config["dataset"]["threshold"],
        settings=canonical(config["threshold_calibration"]),
    script:
        "../scripts/threshold.py"
