"""Configuration: validation against the JSON schema, per-rule views and seeds.

The config is read once, in the Snakefile; rules get only the keys they use (the views
below), so that a change reruns only what it affects.
"""

from __future__ import annotations

import hashlib
import math
import re
from pathlib import Path

import yaml

from .errors import ConfigError, InputError

NAME = re.compile(r"^[A-Za-z0-9_]+$")  # map and texture names: no path separators, no '-'


def load_yaml(path) -> dict:
    """Read a YAML file with the safe loader (no object construction from the file)."""
    try:
        with open(path) as stream:
            data = yaml.safe_load(stream)
    except FileNotFoundError:
        raise ConfigError(f"{path}: config file not found") from None
    except yaml.YAMLError as error:
        raise ConfigError(f"{path}: not valid YAML ({error})") from None
    return data or {}


def _key(path) -> str:
    return ".".join(str(p) for p in path) or "(top level)"


def catalogues() -> dict[tuple[str, ...], list[str]]:
    """The schema's enums that the package's registries own, by their place in the schema: the
    map kinds (terrain.RECIPES and the file kinds), the architectures (models.ARCHITECTURES) and
    the robot kinds (robots.KINDS),
    so that a new recipe or architecture is valid config without an edit of the schema. Both
    registries import no torch (the Snakefile validates at every DAG build)."""
    from .models import ARCHITECTURES
    from .robots import KINDS as ROBOT_KINDS
    from .terrain import FILE_KINDS, RECIPES

    kinds, architectures = [*RECIPES, *FILE_KINDS], list(ARCHITECTURES)
    return {
        ("maps", "additionalProperties", "properties", "kind"): kinds,
        ("training", "properties", "architecture"): architectures,
        ("selection", "properties", "models", "propertyNames"): architectures,
        ("robots", "additionalProperties", "properties", "kind"): list(ROBOT_KINDS),
    }


def with_catalogues(schema: dict) -> dict:
    """``schema`` with the enums of :func:`catalogues` filled in (the schema file leaves them out)."""
    for place, names in catalogues().items():
        node = schema["properties"]
        for key in place:
            node = node[key]
        node["enum"] = names
    return schema


def validate_config(config: dict, schema_path) -> dict:
    """Check ``config`` against the schema (with the registries' enums, :func:`with_catalogues`)
    and the cross-references; raise one ConfigError naming the key at fault. Returns the config
    with schema defaults filled in."""
    import jsonschema

    schema = with_catalogues(load_yaml(schema_path))
    validator_class = jsonschema.validators.validator_for(schema)

    def set_defaults(validator, properties, instance, schema):
        if isinstance(instance, dict):
            for name, sub in properties.items():
                if "default" in sub and name not in instance:
                    instance[name] = sub["default"]
        yield from validator_class.VALIDATORS["properties"](validator, properties, instance, schema)

    filling = jsonschema.validators.extend(validator_class, {"properties": set_defaults})
    error = jsonschema.exceptions.best_match(filling(schema).iter_errors(config))
    if error is not None:
        where = _key(error.absolute_path)
        if error.validator == "required":
            missing = error.message.split("'")[1] if "'" in error.message else error.message
            raise ConfigError(f"config key {_key([*error.absolute_path, missing])}: required but missing")
        if error.validator == "additionalProperties" and "does not match" in error.message:
            raise ConfigError(f"config key {where}: {error.message} (names may hold letters, digits and _ only)")
        raise ConfigError(f"config key {where}: {error.message}")

    from .robots import parse_robots, robots_config
    from .terrain import RECIPES, check_params, crop_dem

    if not config.get("robots") and not config.get("robot"):
        raise ConfigError("config key robots: required but missing (or the old single robot:)")
    config["robots"] = robots_config(config)
    parse_robots(config)  # each kind's keys, one line naming the one at fault
    for name, spec in config["maps"].items():
        if not NAME.match(name):
            raise ConfigError(f"config key maps.{name}: map names may hold letters, digits and _ only")
        for texture in spec["textures"]:
            if texture != "none" and texture not in config.get("textures", {}):
                raise ConfigError(f"config key maps.{name}.textures: unknown texture {texture!r}")
        if spec["kind"] == "file" and "path" not in spec:
            raise ConfigError(f"config key maps.{name}.path: required for kind 'file'")
        try:  # a recipe's params, composite's nested recipes too, and a DEM's crop, at DAG build
            if spec["kind"] in RECIPES:
                check_params(spec["kind"], spec["params"], f"config key maps.{name}.params")
            elif spec["kind"] == "dem":
                crop_dem(spec["params"], f"config key maps.{name}.params")
        except InputError as error:
            raise ConfigError(str(error)) from None
    for key in ("obstacle", "slope"):
        if config["threshold_calibration"][key] not in config["maps"]:
            raise ConfigError(
                f"config key threshold_calibration.{key}: unknown map {config['threshold_calibration'][key]!r}"
            )
    for name in config["travmap"]["maps"]:
        if name not in config["maps"]:
            raise ConfigError(f"config key travmap.maps: unknown map {name!r}")
    for name, ends in config["travmap"].get("paths", {}).items():
        if name not in config["travmap"]["maps"]:
            raise ConfigError(
                f"config key travmap.paths.{name}: not a map of travmap.maps ({', '.join(config['travmap']['maps'])})"
            )
        for end in ("start", "goal"):
            if not all(math.isfinite(v) for v in ends[end]):
                raise ConfigError(f"config key travmap.paths.{name}.{end}: {ends[end]} is not a finite point")
    if not any("classification" in tasks for tasks in config["selection"]["models"].values()):
        raise ConfigError("config key selection.models: no classification model to select the best from")
    from .fit import check_reference_runs

    check_reference_runs(config)
    roles = [spec["role"] for spec in config["maps"].values()]
    if "train" not in roles:
        raise ConfigError("config key maps: no map has role 'train'")
    if config["selection"]["criterion"] == "validation_maps" and "validation" not in roles:
        raise ConfigError("config key selection.criterion: validation_maps, but no map has role 'validation'")
    return config


def canonical(value):
    """``value`` with every mapping's keys sorted, recursively. Snakemake compares params by
    their text, so a reordered config must not read as a change (nor rerun anything)."""
    if isinstance(value, dict):
        return {key: canonical(value[key]) for key in sorted(value)}
    if isinstance(value, (list, tuple)):
        return [canonical(v) for v in value]
    return value


def derive_seed(base: int, *parts) -> int:
    """A 31-bit seed from the config seed and names (stable across runs and machines)."""
    text = "/".join([str(base), *map(str, parts)])
    return int.from_bytes(hashlib.blake2b(text.encode(), digest_size=8).digest(), "little") % (2**31)


def terrain_view(config: dict, name: str) -> dict:
    """What the terrain rule of map ``name`` needs: nothing about runs, roles or spawns."""
    spec = config["maps"][name]
    view = {
        "kind": spec["kind"],
        "height": spec["height"],
        "size": spec.get("size", config["terrain"]["size"]),
        "resolution": config["terrain"]["resolution"],
        "params": spec.get("params", {}),
        "seed": derive_seed(config["seed"], "terrain", name),
    }
    for key in ("path", "file_resolution"):
        if key in spec:
            view[key] = spec[key]
    return canonical(view)


# the split that holds the runs of a map of each role (traversability.dataset.split_runs; a
# train map's runs are split between train and val)
ROLE_SPLITS = {"train": "train", "validation": "val", "test": "test", "evaluation": "evaluation"}


def analysed_maps(maps: dict) -> dict[str, dict]:
    """The maps that the error analysis (rule error_analysis) describes, from the config's
    ``maps``: every test map and every validation or evaluation map of kind ``file`` or ``dem``
    (real terrain), as {map: {"split": the split that holds it, "kind": its kind}}."""
    return {
        name: {"split": ROLE_SPLITS[spec["role"]], "kind": spec["kind"]}
        for name, spec in maps.items()
        if spec["role"] == "test" or (spec["role"] in ("validation", "evaluation") and spec["kind"] in ("file", "dem"))
    }


def simulation_tuples(config: dict) -> list[tuple[str, str, str]]:
    """Every (map, texture, spawn) row of the study, in config order: each map's config spawns,
    then, for a train map, the spawn :func:`round_spawn` of each round of ``active`` (1 to
    ``active.rounds``; see :mod:`traversability.active`)."""
    rounds = (config.get("active") or {}).get("rounds", 0)
    return [
        (name, texture, spawn)
        for name, spec in config["maps"].items()
        for texture in spec["textures"]
        for spawn in [*spec["spawns"], *(round_spawn(r) for r in range(1, rounds + 1) if spec["role"] == "train")]
    ]


# The spawn name of active round r's rows (rounds 1, 2, ...; the config's spawns are round 0):
# its poses are drawn where the model of the rounds before is least certain (traversability.active)
ROUND_SPAWN = "round{round}"


def round_spawn(round_: int) -> str:
    """The spawn name of active round ``round_``'s rows, ``round{round}``."""
    return ROUND_SPAWN.format(round=int(round_))


def spawn_round(spawn: str) -> int:
    """The active round of a row's spawn name: r for ``round{r}``, 0 for a config spawn."""
    prefix = ROUND_SPAWN.split("{")[0]
    tail = str(spawn)[len(prefix) :]
    return int(tail) if str(spawn).startswith(prefix) and tail.isdigit() else 0


# The names of a textured map and of one (map, texture, spawn) row in file names, the rules'
# wildcard patterns; the one place they are spelled (texture_id and tuple_id build them,
# parse_texture_id and parse_tuple_id read them back, tuple_of_file reads a file's).
TEXTURED = "{map}-{texture}"
TUPLE = "{map}-{texture}-{spawn}"


def _parse(name: str, pattern: str, parts: int) -> tuple[str, ...]:
    fields = str(name).split("-")
    if len(fields) != parts:
        raise ValueError(f"{name!r} is not a {pattern} name ({parts} names without '-', joined by '-')")
    return tuple(fields)


def texture_id(map_name: str, texture: str) -> str:
    """The name of map ``map_name`` with ``texture`` (``"none"``: untextured), ``{map}-{texture}``:
    its heightmap is ``maps/{texture_id}.npz``."""
    return TEXTURED.format(map=map_name, texture=texture)


def parse_texture_id(name: str) -> tuple[str, str]:
    """(map, texture) of a :func:`texture_id`; a ValueError naming ``name`` if it is none (names
    hold no '-', see NAME)."""
    map_name, texture = _parse(name, TEXTURED, 2)
    return map_name, texture


def tuple_id(map_name: str, texture: str, spawn: str) -> str:
    """The name of the (map, texture, spawn) row in file names, ``{map}-{texture}-{spawn}``."""
    return TUPLE.format(map=map_name, texture=texture, spawn=spawn)


def parse_tuple_id(name: str) -> tuple[str, str, str]:
    """(map, texture, spawn) of a :func:`tuple_id`; a ValueError naming ``name`` if it is none
    (names hold no '-', see NAME)."""
    map_name, texture, spawn = _parse(name, TUPLE, 3)
    return map_name, texture, spawn


def tuple_of_file(path) -> tuple[str, str, str]:
    """(map, texture, spawn) of a per-tuple file, named ``{tuple_id}.<suffixes>`` (the name's
    part before its first '.'): ``labels/bars1-none-random.parquet`` and
    ``runs/bars1-none-random.runs.parquet`` are both ("bars1", "none", "random"). A file
    named otherwise is an InputError naming it."""
    try:
        return parse_tuple_id(Path(path).name.split(".")[0])
    except ValueError as error:
        raise InputError(f"{path}: not a per-tuple file ({error})") from None
