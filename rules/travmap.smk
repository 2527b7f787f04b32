# Traversability maps over whole terrains with the selected model.


rule travmap:
    input:
        model=rules.select.output.model,
        heightmap=rules.terrain.output.heightmap,
    output:
        travmap="<results>/travmaps/{map}.npz",
        figure="<results>/travmaps/{map}.png",
    params:
        headings=config["travmap"]["headings"],
        stride=config["travmap"]["stride"],
        free_headings=config["travmap"]["free_headings"],
        free_stride=config["travmap"]["free_stride"],
        precision=config["travmap"]["precision"],
        compile=config["travmap"]["compile"],
    log:
        rule_log("travmap", "{map}"),
    benchmark:
        rule_benchmark("travmap", "{map}")
    resources:
        mem_mb=2000,
        runtime=30,
    threads: 2
    conda:
        "../envs/traversability.yaml"
    script:
        "../scripts/travmap.py"
