# Terrain: heightmaps from the catalogue, then rock textures on top.


rule terrain:
    input:
        # a user heightmap file is an input: replacing it reruns its map onward
        user_file=map_file,
    output:
        heightmap="<results>/maps/{map}.npz",
        preview="<results>/maps/{map}.png",
    log:
        rule_log("terrain", "{map}"),
    benchmark:
        rule_benchmark("terrain", "{map}")
    priority: CHAIN_ROOT_PRIORITY
    conda:
        "../envs/traversability.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    params:
        spec=map_spec,
    script:
        "../scripts/terrain.py"


# the heightmap file of each map of the config, without texture
HEIGHTMAPS = {name: rules.terrain.output.heightmap.format(map=name) for name in config["maps"]}


rule texture:
    input:
        heightmap=rules.terrain.output.heightmap,
    output:
        heightmap=f"<results>/maps/{TEXTURED}.npz",
    log:
        rule_log("texture", TEXTURED),
    benchmark:
        rule_benchmark("texture", TEXTURED)
    priority: CHAIN_ROOT_PRIORITY
    conda:
        "../envs/traversability.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    params:
        texture=texture_spec,
    script:
        "../scripts/texture.py"


# the terrains' figures for the report, drawn once the maps exist: beside the simulations,
# not at the end of the run, and not again when only a model changes
rule gallery:
    input:
        maps=list(HEIGHTMAPS.values()),
    output:
        figures="<results>/maps/gallery.json",
    log:
        rule_log("gallery"),
    benchmark:
        rule_benchmark("gallery")
    conda:
        "../envs/traversability.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    script:
        "../scripts/gallery.py"
