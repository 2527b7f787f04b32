# Traversability maps over whole terrains with the selected model.


rule travmap:
    input:
        model=rules.select.output.model,
        heightmap=rules.terrain.output.heightmap,
    output:
        travmap="<results>/travmaps/{map}.npz",
        figure="<results>/travmaps/{map}.png",
    log:
        rule_log("travmap", "{map}"),
    benchmark:
        rule_benchmark("travmap", "{map}")
    conda:
        "../envs/traversability.yaml"
    threads: 2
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
