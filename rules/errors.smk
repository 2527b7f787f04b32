# Where the selected model is wrong: terrain descriptors of the analysed maps' patches
# (every test map, the validation and evaluation maps of real terrain) against its errors and the walks.

# {map: {split, kind}} of the maps the error analysis describes
ERROR_MAPS = canonical(analysed_maps(config["maps"]))


rule error_analysis:
    input:
        # every candidate's predictions: the job reads the one that best.json names
        predictions=per_model(rules.evaluate.output.predictions, CLASSIFIER_ROWS),
        selection=rules.select.output.selection,
        train=rules.merge.output.train,
        val=rules.merge.output.val,
        test=rules.merge.output.test,
        evaluation=rules.merge.output.evaluation,
        # the analysed maps' patches, and the train split's for the reference of each bin
        patches=PATCHES,
        calibration=rules.calibrate.output.calibration,
        repeats=rules.repeatability.output.repeats,
    output:
        summary=f"{OWN}/errors/summary.json",
        bins=f"{OWN}/errors/bins.parquet",
        patches=f"{OWN}/errors/patches.parquet",
        figures=f"{OWN}/errors/figures.json",
    log:
        robot_log("error_analysis"),
    benchmark:
        robot_benchmark("error_analysis")
    conda:
        "../envs/traversability.yaml"
    threads: 1
    resources:
        mem_mb=3000,
        runtime=20,
    params:
        maps=ERROR_MAPS,
        threshold=threshold_spec,
    script:
        "../scripts/error_analysis.py"
