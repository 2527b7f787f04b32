# Simulation: spawn poses, then one job per (map, texture, spawn) running every run of the row.


rule spawns:
    input:
        heightmap=rules.texture.output.heightmap,
    output:
        spawns=f"<results>/spawns/{TUPLE}.parquet",
    params:
        spawn=spawn_spec,
    log:
        rule_log("spawns", TUPLE),
    benchmark:
        rule_benchmark("spawns", TUPLE)
    resources:
        mem_mb=1000,
        runtime=10,
    threads: 1
    conda:
        "../envs/traversability.yaml"
    script:
        "../scripts/spawns.py"


rule simulate:
    input:
        heightmap=rules.texture.output.heightmap,
        spawns=rules.spawns.output.spawns,
        urdf=URDF,
    output:
        trajectories=f"<results>/runs/{TUPLE}.parquet",
        runs=f"<results>/runs/{TUPLE}.runs.parquet",
    params:
        body=robot_body(config),
        gait=gait(),
        physics=physics(),
        max_time=lookup(dpath="maps/{map}/max_time", within=config),
        seed=lambda wc: derive_seed(
            config["seed"], "simulate", wc.map, wc.texture, wc.spawn
        ),
    log:
        rule_log("simulate", TUPLE),
    benchmark:
        rule_benchmark("simulate", TUPLE)
    resources:
        mem_mb=2000,
        runtime=120,
    threads: 1
    conda:
        "../envs/traversability.yaml"
    script:
        "../scripts/simulate.py"
