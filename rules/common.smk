# Config validation, helper functions and target lists shared by every rule.
import sys

from traversability.config import (
    canonical,
    derive_seed,
    simulation_tuples,
    terrain_view,
    tuple_id,
    validate_config,
)
from traversability.errors import ConfigError
from traversability.study import study_config

try:
    validate_config(config, workflow.source_path("../schemas/config.schema.yaml"))
except ConfigError as error:
    sys.exit(f"Invalid configuration: {error}")


wildcard_constraints:
    map=r"[A-Za-z0-9_]+",
    texture=r"[A-Za-z0-9_]+",
    spawn=r"random|flat",
    robot=r"[A-Za-z0-9_]+",
    arch=r"[a-z0-9x\-]+",
    stage=r"final|selection",
    task=r"classification|regression",
    seed=r"\d+",
    split=r"train|val|test|evaluation",
    baseline=r"majority|hog_rf",


ROBOT = config["robot"]["name"]
TUPLES = simulation_tuples(config)
TUPLE_IDS = [tuple_id(*t) for t in TUPLES]
TRAINING = canonical(
    {k: v for k, v in config["training"].items() if k not in ("architecture", "task", "seed")}
)
SELECTION = config["selection"]
# the final model gets the full training budget; the selection matrix the sample budget of
# selection.epochs / selection.samples_per_epoch. Names are "{stage}/{arch}-{task}-{seed}".
FINAL = f"final/{config['training']['architecture']}-classification-{config['training']['seed']}"
SELECTED = [
    f"selection/{arch}-{task}-{seed}"
    for arch, tasks in SELECTION["models"].items()
    for task in tasks
    for seed in SELECTION["seeds"]
]
MODELS = [FINAL] + SELECTED
CLASSIFIERS = [m for m in MODELS if "-classification-" in m]


def training_settings(wildcards):
    """The training settings of one model: the selection matrix overrides the budget."""
    settings = dict(TRAINING)
    if wildcards.stage == "selection":
        for key in ("epochs", "samples_per_epoch"):
            if SELECTION.get(key) is not None:
                settings[key] = SELECTION[key]
    settings.update(architecture=wildcards.arch, task=wildcards.task, seed=int(wildcards.seed))
    return canonical(settings)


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
            "seed": derive_seed(
                config["seed"], "texture", wildcards.map, wildcards.texture
            ),
        }
    )


def spawn_spec(wildcards):
    spec = config["maps"][wildcards.map]
    return canonical({
        "strategy": wildcards.spawn,
        "runs": spec["runs"],
        "margin": config["simulation"]["spawn_margin"],
        "seed": derive_seed(
            config["seed"], "spawn", wildcards.map, wildcards.texture, wildcards.spawn
        ),
    })


def robot_body(config):
    return canonical({k: v for k, v in config["robot"].items() if k != "gait"})


def gait():
    return canonical(config["robot"].get("gait", {}))


def physics():
    return canonical(
        {k: v for k, v in config["simulation"].items() if k != "spawn_margin"}
    )


def map_roles():
    return canonical({name: spec["role"] for name, spec in config["maps"].items()})


def rule_log(name, pattern=""):
    return f"results/logs/{name}/{pattern or name}.log"


def rule_benchmark(name, pattern=""):
    return f"results/benchmarks/{name}/{pattern or name}.tsv"


def example_tuple():
    """The simulation row drawn in the report's dataset figures: a bars map if there is one
    (walls make both labels visible), else the first training row."""
    train = [t for t in TUPLES if config["maps"][t[0]]["role"] == "train"]
    bars = [t for t in train if config["maps"][t[0]]["kind"] == "bars"]
    return (bars or train)[0]


EXAMPLE = tuple_id(*example_tuple())
EXAMPLE_MAP = f"{example_tuple()[0]}-{example_tuple()[1]}"
