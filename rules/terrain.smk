# Terrain: heightmaps from the catalogue, rock textures on top, and the robot model.


rule terrain:
    input:
        # a user heightmap file is an input: replacing it reruns its map onward
        user_file=map_file,
    output:
        heightmap="results/maps/{map}.npz",
        preview="results/maps/{map}.png",
    params:
        spec=map_spec,
    log:
        rule_log("terrain", "{map}"),
    benchmark:
        rule_benchmark("terrain", "{map}")
    resources:
        mem_mb=1000,
        runtime=10,
    threads: 1
    conda:
        "../envs/traversability.yaml"
    script:
        "../scripts/terrain.py"


rule texture:
    input:
        heightmap=rules.terrain.output.heightmap,
    output:
        heightmap="results/maps/{map}-{texture}.npz",
    params:
        texture=texture_spec,
    log:
        rule_log("texture", "{map}-{texture}"),
    benchmark:
        rule_benchmark("texture", "{map}-{texture}")
    resources:
        mem_mb=1000,
        runtime=10,
    threads: 1
    conda:
        "../envs/traversability.yaml"
    script:
        "../scripts/texture.py"


rule robot:
    output:
        urdf="results/robot/{robot}.urdf",
    params:
        body=robot_body(config),
    log:
        rule_log("robot", "{robot}"),
    benchmark:
        rule_benchmark("robot", "{robot}")
    resources:
        mem_mb=500,
        runtime=5,
    threads: 1
    conda:
        "../envs/traversability.yaml"
    script:
        "../scripts/robot.py"


rule calibrate:
    input:
        urdf=rules.robot.output.urdf,
    output:
        calibration="results/calibration/{robot}.json",
    params:
        body=robot_body(config),
        gait=gait(),
        physics=physics(),
        calibration=canonical(config["calibration"]),
        dt=config["dataset"]["dt"],
        drop_first=config["dataset"]["drop_first"],
        resolution=config["terrain"]["resolution"],
    log:
        rule_log("calibrate", "{robot}"),
    benchmark:
        rule_benchmark("calibrate", "{robot}")
    resources:
        mem_mb=1000,
        runtime=30,
    threads: 1
    conda:
        "../envs/traversability.yaml"
    script:
        "../scripts/calibrate.py"


rule threshold:
    input:
        obstacle=f"results/maps/{config['threshold_calibration']['obstacle']}.npz",
        slope=f"results/maps/{config['threshold_calibration']['slope']}.npz",
        urdf=rules.robot.output.urdf.format(robot=ROBOT),
    output:
        result="results/threshold/threshold.json",
        figures="results/threshold/figures.json",
    params:
        body=robot_body(config),
        gait=gait(),
        physics=physics(),
        dt=config["dataset"]["dt"],
        threshold=config["dataset"]["threshold"],
        settings=canonical(config["threshold_calibration"]),
    log:
        rule_log("threshold"),
    benchmark:
        rule_benchmark("threshold")
    resources:
        mem_mb=1000,
        runtime=10,
    threads: 1
    conda:
        "../envs/traversability.yaml"
    script:
        "../scripts/threshold.py"
