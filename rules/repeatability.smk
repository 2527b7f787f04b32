# Repeatability: walks again from sampled held-out poses (independent of the model).
#
# One job per held-out map and texture (role validation, test or evaluation), which needs only
# that map's own files: it runs while the rest of the data is simulated, reruns alone when its
# map changes, and on one core beside a training that does not scale past one. One job for the
# train maps' validation runs, which the merge picks. rule repeatability gathers them.


rule repeat_map:
    input:
        labels=map_tuples(rules.label.output.labels),
        parsed=map_tuples(rules.parse.output.parsed),
        runs=map_tuples(rules.simulate.output.runs),
        heightmaps=[rules.texture.output.heightmap],
        urdf=rules.robot.output.urdf,
    output:
        repeats=f"{OWN}/repeatability/maps/{{map}}-{{texture}}.parquet",
    log:
        robot_log("repeat_map", "{map}-{texture}"),
    benchmark:
        robot_benchmark("repeat_map", "{map}-{texture}")
    conda:
        "../envs/traversability.yaml"
    threads: 1
    resources:
        mem_mb=1500,
        runtime=30,
    params:
        split=lambda wc: ROLE_SPLITS[config["maps"][wc.map]["role"]],
        poses=config["repeatability"]["held_out_poses"],
        options=repeat_options(),
        robot=robot_spec,
        physics=physics(),
        seed=lambda wc: derive_seed(config["seed"], "repeatability", wc.map, wc.texture),
    script:
        "../scripts/repeat_walks.py"


rule repeat_val:
    input:
        labels=[rules.merge.output.val],
        parsed=val_tuples(rules.parse.output.parsed),
        runs=val_tuples(rules.simulate.output.runs),
        heightmaps=sorted(
            expand(rules.texture.output.heightmap, zip, **zipped([r for r in TEXTURE_ROWS if is_train(r["map"])]))
        ),
        urdf=rules.robot.output.urdf,
    output:
        repeats=f"{OWN}/repeatability/val.parquet",
    log:
        robot_log("repeat_val"),
    benchmark:
        robot_benchmark("repeat_val")
    conda:
        "../envs/traversability.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=30,
    params:
        split="val",
        # the train maps' validation runs only: those of the maps of role validation are
        # their repeat_map jobs'
        maps=sorted(m for m in config["maps"] if is_train(m)),
        poses=config["repeatability"]["poses"],
        options=repeat_options(),
        robot=robot_spec,
        physics=physics(),
        seed=derive_seed(config["seed"], "repeatability"),
    script:
        "../scripts/repeat_walks.py"


rule repeatability:
    input:
        val=rules.repeat_val.output.repeats,
        maps=[rules.repeat_map.output.repeats.format(robot="{robot}", **row) for row in HELD_OUT_ROWS],
    output:
        repeats=f"{OWN}/repeatability/repeats.parquet",
    log:
        robot_log("repeatability"),
    benchmark:
        robot_benchmark("repeatability")
    conda:
        "../envs/traversability.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    script:
        "../scripts/repeatability.py"
