# Config validation, helper functions and target lists shared by every rule.
import sys
from types import SimpleNamespace

from traversability.config import (
    ROLE_SPLITS,
    TEXTURED,
    TUPLE,
    analysed_maps,
    canonical,
    derive_seed,
    simulation_tuples,
    spawn_round,
    terrain_view,
    validate_config,
)
from traversability import fit as fitting
from traversability.errors import ConfigError
from traversability.precision import cpu_trains_in
from traversability.reference_runs import label_rule
from traversability.robots import resolve_urdf, robot_view, threshold_view
from traversability.study import study_config

try:
    validate_config(config, workflow.source_path("../schemas/config.schema.yaml"))
except ConfigError as error:
    sys.exit(f"Invalid configuration: {error}")


wildcard_constraints:
    map=r"[A-Za-z0-9_]+",
    texture=r"[A-Za-z0-9_]+",
    spawn=r"random|flat|edges|round\d+",
    round=r"\d+",
    robot=r"[A-Za-z0-9_]+",
    arch=r"[a-z0-9x\-]+",
    stage=r"final|selection",
    task=r"classification|regression",
    seed=r"\d+",
    split=r"train|val|test|evaluation",
    baseline=r"majority|hog_rf",


# name -> description (validate_config reads the old single robot: as one robot); the first
# robot's results fill the report's single-robot sections, every robot gets a card
ROBOTS = config["robots"]
ROBOT_NAMES = list(ROBOTS)
PRIMARY = ROBOT_NAMES[0]
# every robot's own files sit under <results>/{robot}/; maps, textures and spawns are shared
OWN = "<results>/{robot}"
TUPLES = simulation_tuples(config)
TRAINING = canonical({k: v for k, v in config["training"].items() if k not in ("architecture", "task", "seed")})
SELECTION = config["selection"]
# the maps whose mean ROC AUC ranks the candidates of rule select (selection.criterion
# validation_maps: the maps of role validation), or none: the whole val split's ROC AUC
# (traversability.selection); a training ranks its epochs by the whole val split
VALIDATION_MAPS = (
    sorted(m for m, spec in config["maps"].items() if spec["role"] == "validation")
    if SELECTION["criterion"] == "validation_maps"
    else []
)
ENSEMBLE = config.get("ensemble")
# A model is named "{stage}/{arch}-{task}-{seed}" (MODEL). The final model gets the full
# training budget, once per ensemble member (seeds training.seed, training.seed + 1, ...); the
# selection matrix the budget of selection.epochs / samples_per_epoch. The ensemble of the
# final models is "final/ensemble-classification-{first seed}" (rule ensemble).
MODEL = "{stage}/{arch}-{task}-{seed}"
FINALS = [
    dict(
        stage="final",
        arch=config["training"]["architecture"],
        task="classification",
        seed=config["training"]["seed"] + member,
    )
    for member in range(ENSEMBLE["members"] if ENSEMBLE else 1)
]
FINAL = FINALS[0]
ENSEMBLED = [dict(FINAL, arch="ensemble")] if ENSEMBLE else []
SELECTED = [
    dict(stage="selection", arch=arch, task=task, seed=seed)
    for arch, tasks in SELECTION["models"].items()
    for task in tasks
    for seed in SELECTION["seeds"]
]
# the models trained, and the models evaluated (those and the ensemble): every classifier of
# the second list is a candidate of the selection
MODEL_ROWS = FINALS + SELECTED
EVALUATED_ROWS = MODEL_ROWS + ENSEMBLED
CLASSIFIER_ROWS = [m for m in EVALUATED_ROWS if m["task"] == "classification"]


def zipped(rows):
    """Rows of wildcards (dicts with the same keys) as expand(..., zip)'s columns."""
    return {key: [row[key] for row in rows] for key in rows[0]}


# the wildcards of every job of a per-row rule, per-model rule and per-map rule
TUPLE_ROWS = [dict(map=m, texture=t, spawn=s) for m, t, s in TUPLES]
ROBOT_ROWS = [dict(robot=r) for r in ROBOT_NAMES]
TEXTURE_ROWS = [dict(map=m, texture=t) for m, t in dict.fromkeys((m, t) for m, t, _ in TUPLES)]
# the rows whose spawns rule spawns draws (the config's strategies), and those of the active
# rounds (spawn "round{r}": their spawns are a robot's, drawn by rule round_spawns)
SPAWN_ROWS = [row for row in TUPLE_ROWS if spawn_round(row["spawn"]) == 0]
ACTIVE = config["active"]
ROUNDS = list(range(1, ACTIVE["rounds"] + 1))
ROUND = f"{OWN}/active/round{{round}}"
ROUND_SPAWNS = f"{ROUND}/spawns/{TEXTURED}.parquet"
MAP_ROWS = [dict(map=m) for m in config["maps"]]


def per_tuple(pattern, robot=None):
    """``pattern`` (a path with {map}, {texture} and {spawn}) for every simulation row, in config
    order; a {robot} in it is left for the rule's own wildcard, or filled with ``robot``."""
    paths = expand(pattern, zip, **zipped(TUPLE_ROWS), allow_missing=True)
    return paths if robot is None else expand(paths, robot=robot)


def per_model(pattern, rows=MODEL_ROWS, robot=None):
    """``pattern`` (a path with {stage}, {arch}, {task} and {seed}) for every model of ``rows``;
    {robot} as in :func:`per_tuple`."""
    paths = expand(pattern, zip, **zipped(rows), allow_missing=True)
    return paths if robot is None else expand(paths, robot=robot)


def primary(path):
    """``path`` (with a {robot}) of the first robot, whose results the single-robot sections show."""
    return path.format(robot=PRIMARY)


def compared(path):
    """``path`` (with a {robot}) for every robot when the report compares several; else none."""
    return expand(path, robot=ROBOT_NAMES) if len(ROBOT_NAMES) > 1 else []


def compared_map():
    """The map whose traversability the report draws for each robot side by side: the first
    travmap map with role test, else the first travmap map."""
    drawn = config["travmap"]["maps"]
    tests = [m for m in drawn if config["maps"][m]["role"] == "test"]
    return (tests or drawn or [None])[0]


def per_robot(rows):
    """``rows`` of wildcards once for every robot (the jobs of a rule with a {robot} wildcard)."""
    return [dict(robot=r, **row) for r in ROBOT_NAMES for row in rows]


def train_threads(wildcards):
    """Rule train's threads. These small networks train as fast on one thread as on two in
    bfloat16 and 1.2 times as fast on two in float32 (benchmarks/training.py --threads, README
    "Performance"): a model takes one, so that the other core walks, trains or evaluates
    beside it, but the final model takes two where this machine's CPU trains it in float32
    and it is the run's only one (one robot, no ensemble of several members): the longest job
    of the run, which nothing else waits beside at the end. Several final models train side
    by side on one thread each, twice the throughput of one after another on two."""
    if wildcards.stage != "final" or cpu_trains_in(TRAINING.get("precision", "auto")) == "bfloat16":
        return 1
    return 2 if len(FINALS) * len(ROBOT_NAMES) == 1 else 1


def evaluate_threads(wildcards):
    """Rule evaluate's threads: two for the final model of a run of one robot, evaluated at
    the end with nothing beside it (the ensemble, where there is one: its members are
    evaluated beside each other's training); one for the selection's, evaluated while the
    walks of the train maps (repeat_val) hold the other core: with two they waited for it,
    one core idle for a minute of the default run. Several robots' final models train and
    are evaluated side by side, on one thread each, as train_threads gives them."""
    if wildcards.stage != "final" or len(ROBOT_NAMES) > 1:
        return 1
    return 1 if wildcards.arch != "ensemble" and len(FINALS) > 1 else 2


def training_settings(wildcards):
    """The training settings of one model: the selection matrix overrides the budget."""
    settings = dict(TRAINING)
    if wildcards.stage == "selection":
        for key in ("epochs", "samples_per_epoch"):
            if SELECTION.get(key) is not None:
                settings[key] = SELECTION[key]
    settings.update(architecture=wildcards.arch, task=wildcards.task, seed=int(wildcards.seed))
    return canonical(settings)


def training_budget(stage):
    """The epochs and samples per epoch of the final model or of the selection matrix."""
    settings = training_settings(SimpleNamespace(**{**FINAL, "stage": stage}))
    return canonical({key: settings[key] for key in ("epochs", "samples_per_epoch")})


def map_spec(wildcards):
    return terrain_view(config, wildcards.map)


def map_file(wildcards):
    spec = config["maps"][wildcards.map]
    return [spec["path"]] if spec["kind"] == "file" else []


def texture_spec(wildcards):
    if wildcards.texture == "none":
        return {"height": 0.0}
    return canonical(
        {
            **config["textures"][wildcards.texture],
            "seed": derive_seed(config["seed"], "texture", wildcards.map, wildcards.texture),
        }
    )


def spawns_file(wildcards):
    """The spawns of a row: the shared ones of its strategy (rule spawns), or its robot's of
    an active round (rule round_spawns)."""
    r = spawn_round(wildcards.spawn)
    if r == 0:
        return rules.spawns.output.spawns.format(map=wildcards.map, texture=wildcards.texture, spawn=wildcards.spawn)
    return ROUND_SPAWNS.format(robot=wildcards.robot, round=r, map=wildcards.map, texture=wildcards.texture)


def spawn_spec(wildcards):
    spec = config["maps"][wildcards.map]
    return canonical(
        {
            "strategy": wildcards.spawn,
            "runs": spec["runs"],
            "margin": config["simulation"]["spawn_margin"],
            "seed": derive_seed(config["seed"], "spawn", wildcards.map, wildcards.texture, wildcards.spawn),
        }
    )


def robot_spec(wildcards):
    """Robot {robot}'s body and controller, as robots.robot_from_view reads them (no threshold)."""
    return canonical(robot_view(wildcards.robot, ROBOTS[wildcards.robot]))


def threshold_spec(wildcards):
    """What robot {robot}'s label threshold is made of (robots.label_threshold adds its calibration)."""
    return canonical(threshold_view(wildcards.robot, ROBOTS[wildcards.robot], config["dataset"]["threshold"]))


def robot_file(wildcards):
    """The user's URDF of a robot of kind urdf: an input, so that editing it reruns the robot."""
    spec = ROBOTS[wildcards.robot]
    if spec.get("kind") != "urdf":
        return []
    return [resolve_urdf(spec["urdf"], f"robots.{wildcards.robot}.urdf")]


def physics():
    return canonical({k: v for k, v in config["simulation"].items() if k != "spawn_margin"})


def map_roles():
    return canonical({name: spec["role"] for name, spec in config["maps"].items()})


# Snakemake picks among the jobs ready to run by (priority, size of their temp inputs, size of
# their inputs): a job without inputs (terrain) or with small ones loses to every simulation
# whose inputs exist, and so waits until none is ready. A map whose terrain came last then had
# its whole chain (texture, spawns, simulate, parse, crop, label) at the end, one core idle
# before the merge. The cheap roots of every map's chain go first.
CHAIN_ROOT_PRIORITY = 1


def rule_log(name, pattern=""):
    return f"<logs>/{name}/{pattern or name}.log"


def rule_benchmark(name, pattern=""):
    return f"<benchmarks>/{name}/{pattern or name}.tsv"


def robot_log(name, pattern=""):
    """The log of a job of a per-robot rule: one folder per robot."""
    return rule_log(name, f"{{robot}}/{pattern or name}")


def robot_benchmark(name, pattern=""):
    return rule_benchmark(name, f"{{robot}}/{pattern or name}")


def is_train(map_name):
    return config["maps"][map_name]["role"] == "train"


# -- the repeatability walks (rules/repeatability.smk) -------------------------------
# the (map, texture) rows of the held-out maps, walked each by a job of rule repeat_map
HELD_OUT_ROWS = [row for row in TEXTURE_ROWS if not is_train(row["map"])]


def map_tuples(pattern):
    """``pattern`` (with {robot}, {map}, {texture}, {spawn}) for every simulation row of the
    job's map and texture."""
    return lambda wc: [
        pattern.format(robot=wc.robot, **row)
        for row in TUPLE_ROWS
        if (row["map"], row["texture"]) == (wc.map, wc.texture)
    ]


def val_tuples(pattern):
    """``pattern`` (with {robot}, {map}, {texture}, {spawn}) for every simulation row whose runs
    may be validation runs: the train maps' rows of the config's spawns (an active round's go
    to training only)."""
    return lambda wc: [
        pattern.format(robot=wc.robot, **row)
        for row in TUPLE_ROWS
        if is_train(row["map"]) and spawn_round(row["spawn"]) == 0
    ]


def repeat_options():
    """The walks' settings, shared by rules repeat_map and repeat_val."""
    r = config["repeatability"]
    return canonical(
        {
            "starts": r["starts"],
            "repeats": r["repeats"],
            "jitter": r["jitter"],
            "yaw_jitter": r["yaw_jitter"],
            "dt": config["dataset"]["dt"],
            "drop_first": config["dataset"]["drop_first"],
        }
    )


# -- the active rounds (rules/active.smk) ------------------------------------------------
def rows_before(wildcards):
    """The train rows of the rounds before round {round}."""
    r = int(wildcards.round)
    return [row for row in TUPLE_ROWS if is_train(row["map"]) and spawn_round(row["spawn"]) < r]


def before(pattern):
    """``pattern`` (with {robot}, {map}, {texture}, {spawn}) for every row of :func:`rows_before`."""
    return lambda wc: [pattern.format(robot=wc.robot, **row) for row in rows_before(wc)]


def round_training():
    """The round model's settings: the final model's, at the budget of active:."""
    settings = training_settings(SimpleNamespace(**FINAL))
    settings.update(epochs=ACTIVE["epochs"], samples_per_epoch=ACTIVE["samples_per_epoch"])
    return canonical(settings)


def round_spawn_spec(wildcards):
    spec = {key: ACTIVE[key] for key in ("runs", "headings", "reach", "spacing", "focus")}
    spec.update(
        margin=config["simulation"]["spawn_margin"],
        seed=derive_seed(config["seed"], "round", wildcards.round, wildcards.map, wildcards.texture),
    )
    return canonical(spec)


def example_tuple():
    """The simulation row drawn in the report's dataset figures: a bars map if there is one
    (walls make both labels visible), else the first training row."""
    train = [t for t in TUPLE_ROWS if config["maps"][t["map"]]["role"] == "train"]
    bars = [t for t in train if config["maps"][t["map"]]["kind"] == "bars"]
    return (bars or train)[0]


EXAMPLE = example_tuple()
COMPARED_MAP = compared_map()


# -- the fit of reference_runs: (rules/fit.smk) ----------------------------------------
REFERENCE = config["reference_runs"]
FITS = "<results>/fit/{robot}"


def reference_spec(robot):
    return REFERENCE[robot]


def fit_spec(robot):
    return REFERENCE[robot]["fit"]


def poses_files(wildcards):
    poses = REFERENCE[wildcards.robot]["runs"][wildcards.map]["poses"]
    return [poses] if isinstance(poses, str) else poses


def label_spec(wildcards):
    """The label rule's fields (reference_runs.LabelRule), checked at DAG build."""
    return canonical(dict(vars(label_rule(REFERENCE[wildcards.robot].get("label")))))


def round_inputs(wildcards):
    """Round r's proposal reads round r-1's state and every one of its scored candidates."""
    r = int(wildcards.round)
    if r == 0:
        return {}
    previous = dict(robot=wildcards.robot, round=r - 1)
    return {
        "state": rules.fit_propose.output.state.format(**previous),
        "candidates": [
            rules.fit_candidate.output.score.format(candidate=c, **previous)
            for c in range(fit_spec(wildcards.robot)["population"])
        ],
    }


def fit_maps_of(pattern):
    """``pattern`` for every fit map, in the order of fit.maps (the scripts zip them with it)."""
    return lambda wildcards: [pattern.format(robot=wildcards.robot, map=m) for m in fit_spec(wildcards.robot)["maps"]]


def last_round(robot):
    return fit_spec(robot)["rounds"] - 1


def per_reference_map(pattern, **fixed):
    """``pattern`` for every map of the runs, in their config order (params.maps)."""
    return lambda wc: [pattern.format(robot=wc.robot, map=m, **fixed) for m in REFERENCE[wc.robot]["runs"]]
