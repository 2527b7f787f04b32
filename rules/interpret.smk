# Inside the selected model: feature space, K-Means exemplars and Grad-CAM.


rule interpret:
    input:
        model=rules.select.output.model,
        train=rules.merge.output.train,
        test=rules.merge.output.test,
        patches=PATCHES,
    output:
        figures=f"{OWN}/interpret/figures.json",
    log:
        robot_log("interpret"),
    benchmark:
        robot_benchmark("interpret")
    conda:
        "../envs/traversability.yaml"
    # one: its work is drawing the figures (in the default run 49 s of CPU in 50 s on two)
    threads: 1
    resources:
        mem_mb=3000,
        runtime=30,
    params:
        sample=config["report"]["interpret_sample"],
        clusters=config["report"]["clusters"],
        seed=derive_seed(config["seed"], "interpret"),
    script:
        "../scripts/interpret.py"
