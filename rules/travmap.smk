# Traversability maps over whole terrains with the selected model.


rule travmap:
    input:
        model=rules.select.output.model,
        heightmap=rules.terrain.output.heightmap,
    output:
        travmap=f"{OWN}/travmaps/{{map}}.npz",
        figure=f"{OWN}/travmaps/{{map}}.png",
    log:
        robot_log("travmap", "{map}"),
    benchmark:
        robot_benchmark("travmap", "{map}")
    conda:
        "../envs/traversability.yaml"
    # one: the dense engine's pass is a third of the job (in the default run 50 s of CPU in
    # 72 s on two threads over three maps); it maps beside the interpretation's figures
    threads: 1
    resources:
        mem_mb=2000,
        runtime=30,
    params:
        headings=config["travmap"]["headings"],
        stride=config["travmap"]["stride"],
        free_headings=config["travmap"]["free_headings"],
        free_stride=config["travmap"]["free_stride"],
        precision=config["travmap"]["precision"],
        compile=config["travmap"]["compile"],
    script:
        "../scripts/travmap.py"
