# Simulation: spawn poses (shared by the robots), then one job per (robot, map, texture, spawn)
# running every run of the row.


rule spawns:
    input:
        heightmap=rules.texture.output.heightmap,
    output:
        spawns=f"<results>/spawns/{TUPLE}.parquet",
    log:
        rule_log("spawns", TUPLE),
    benchmark:
        rule_benchmark("spawns", TUPLE)
    priority: CHAIN_ROOT_PRIORITY
    conda:
        "../envs/traversability.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    params:
        spawn=spawn_spec,
    script:
        "../scripts/spawns.py"


rule simulate:
    input:
        heightmap=rules.texture.output.heightmap,
        spawns=spawns_file,
        urdf=rules.robot.output.urdf,
    output:
        trajectories=f"{OWN}/runs/{TUPLE}.parquet",
        runs=f"{OWN}/runs/{TUPLE}.runs.parquet",
    log:
        robot_log("simulate", TUPLE),
    benchmark:
        robot_benchmark("simulate", TUPLE)
    conda:
        "../envs/traversability.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=120,
    params:
        robot=robot_spec,
        physics=physics(),
        max_time=lookup(dpath="maps/{map}/max_time", within=config),
        seed=lambda wc: derive_seed(config["seed"], "simulate", wc.map, wc.texture, wc.spawn),
    script:
        "../scripts/simulate.py"
