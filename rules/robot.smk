# Robot: the URDF model, its flat-ground calibration (patch geometry) and the label threshold's check
# against a bump and a slope, one of each per robot.


rule robot:
    input:
        # a user's URDF file is an input: editing it reruns that robot onward
        user_urdf=robot_file,
    output:
        urdf=f"{OWN}/robot.urdf",
    log:
        robot_log("robot"),
    benchmark:
        robot_benchmark("robot")
    priority: CHAIN_ROOT_PRIORITY
    conda:
        "../envs/traversability.yaml"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    params:
        robot=robot_spec,
    script:
        "../scripts/robot.py"


rule calibrate:
    input:
        urdf=rules.robot.output.urdf,
    output:
        calibration=f"{OWN}/calibration.json",
    log:
        robot_log("calibrate"),
    benchmark:
        robot_benchmark("calibrate")
    priority: CHAIN_ROOT_PRIORITY
    conda:
        "../envs/traversability.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=30,
    params:
        robot=robot_spec,
        physics=physics(),
        calibration=canonical(config["calibration"]),
        dt=config["dataset"]["dt"],
        drop_first=config["dataset"]["drop_first"],
        resolution=config["terrain"]["resolution"],
    script:
        "../scripts/calibrate.py"


rule threshold:
    input:
        obstacle=HEIGHTMAPS[config["threshold_calibration"]["obstacle"]],
        slope=HEIGHTMAPS[config["threshold_calibration"]["slope"]],
        urdf=rules.robot.output.urdf,
        calibration=rules.calibrate.output.calibration,
    output:
        result=f"{OWN}/threshold/threshold.json",
        figures=f"{OWN}/threshold/figures.json",
    log:
        robot_log("threshold"),
    benchmark:
        robot_benchmark("threshold")
    conda:
        "../envs/traversability.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    params:
        robot=robot_spec,
        physics=physics(),
        dt=config["dataset"]["dt"],
        threshold=threshold_spec,
        settings=canonical(config["threshold_calibration"]),
    script:
        "../scripts/threshold.py"


rule card:
    input:
        urdf=rules.robot.output.urdf,
        calibration=rules.calibrate.output.calibration,
    output:
        card=f"{OWN}/card.json",
    log:
        robot_log("card"),
    benchmark:
        robot_benchmark("card")
    conda:
        "../envs/traversability.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=15,
    params:
        robot=robot_spec,
        physics=physics(),
        threshold=threshold_spec,
    script:
        "../scripts/card.py"
