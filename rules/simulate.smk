# Simulation: spawn poses, then one job per (map, texture, spawn) running every run of the row.


rule spawns:
    input:
        heightmap=rules.texture.output.heightmap,
    output:
        spawns="results/spawns/{map}-{texture}-{spawn}.parquet",
    params:
        spawn=spawn_spec,
    log:
        rule_log("spawns", "{map}-{texture}-{spawn}"),
    benchmark:
        rule_benchmark("spawns", "{map}-{texture}-{spawn}")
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
        urdf=f"results/robot/{ROBOT}.urdf",
    output:
        trajectories="results/runs/{map}-{texture}-{spawn}.parquet",
        runs="results/runs/{map}-{texture}-{spawn}.runs.parquet",
    params:
        body=robot_body(config),
        gait=gait(),
        physics=physics(),
        max_time=lambda wc: config["maps"][wc.map]["max_time"],
        seed=lambda wc: derive_seed(
            config["seed"], "simulate", wc.map, wc.texture, wc.spawn
        ),
    log:
        rule_log("simulate", "{map}-{texture}-{spawn}"),
    benchmark:
        rule_benchmark("simulate", "{map}-{texture}-{spawn}")
    resources:
        mem_mb=2000,
        runtime=120,
    threads: 1
    conda:
        "../envs/traversability.yaml"
    script:
        "../scripts/simulate.py"
