# Where the selected model is wrong: terrain descriptors of the analysed maps' patches
# (every test map, the validation and evaluation maps of real terrain) against its errors and the walks.

# {map: {split, kind}} of the maps the error analysis describes, and their patch files
ERROR_MAPS = canonical(analysed_maps(config["maps"]))
ERROR_PATCHES = [path for path, row in zip(PATCHES, TUPLE_ROWS) if row["map"] in ERROR_MAPS]


rule error_analysis:
    input:
        # every candidate's predictions: the job reads the one that best.json names
        predictions=per_model(rules.evaluate.output.predictions, CLASSIFIER_ROWS),
        selection=rules.select.output.selection,
        val=rules.merge.output.val,
        test=rules.merge.output.test,
        evaluation=rules.merge.output.evaluation,
        patches=ERROR_PATCHES,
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
