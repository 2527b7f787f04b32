# Repeatability: fresh walks from sampled held-out poses (independent of the model).


rule repeatability:
    input:
        splits=[rules.merge.output[s] for s in ("val", "test", "evaluation")],
        parsed=per_tuple(rules.parse.output.parsed),
        runs=per_tuple(rules.simulate.output.runs),
        maps=sorted(expand(rules.texture.output.heightmap, zip, **zipped(TEXTURE_ROWS))),
        urdf=rules.robot.output.urdf,
    output:
        repeats=f"{OWN}/repeatability/repeats.parquet",
    log:
        robot_log("repeatability"),
    benchmark:
        robot_benchmark("repeatability")
    conda:
        "../envs/traversability.yaml"
    threads: 2
    resources:
        mem_mb=3000,
        runtime=30,
    params:
        starts=config["repeatability"]["starts"],
        poses=config["repeatability"]["poses"],
        held_out_poses=config["repeatability"]["held_out_poses"],
        # the maps of role validation, walked as held-out ones
        map_poses=canonical(
            {
                m: config["repeatability"]["held_out_poses"]
                for m, s in config["maps"].items()
                if s["role"] == "validation"
            }
        ),
        repeats=config["repeatability"]["repeats"],
        jitter=config["repeatability"]["jitter"],
        yaw_jitter=config["repeatability"]["yaw_jitter"],
        robot=robot_spec,
        physics=physics(),
        dt=config["dataset"]["dt"],
        drop_first=config["dataset"]["drop_first"],
        seed=derive_seed(config["seed"], "repeatability"),
    script:
        "../scripts/repeatability.py"
