"""Bad configs fail with one clear line naming the key, in the package and through Snakemake."""

import copy
import re
from pathlib import Path

import pytest
import yaml
from conftest import ROOT, copy_workflow, snakemake

from traversability.config import (
    derive_seed,
    load_yaml,
    parse_texture_id,
    parse_tuple_id,
    terrain_view,
    texture_id,
    tuple_id,
    tuple_of_file,
    validate_config,
)
from traversability.errors import ConfigError, InputError

SCHEMA = ROOT / "schemas" / "config.schema.yaml"


@pytest.fixture
def config():
    return load_yaml(ROOT / "configs" / "tiny.yaml")


def broken(config, edit):
    config = copy.deepcopy(config)
    edit(config)
    return config


CASES = [
    ("missing key", lambda c: c["dataset"].pop("threshold"), "dataset.threshold: required but missing"),
    (
        "wrong type",
        lambda c: c["dataset"].update(threshold="high"),
        "dataset.threshold: 'high' is not of type 'number'",
    ),
    ("negative size", lambda c: c["terrain"].update(size=-1), "terrain.size: -1"),
    ("unknown kind", lambda c: c["maps"]["bars1"].update(kind="lava"), "maps.bars1.kind: 'lava' is not one of"),
    (
        "unknown architecture",
        lambda c: c["training"].update(architecture="resnet50"),
        "training.architecture: 'resnet50' is not one of ['microresnet-7x7-se'",
    ),
    (
        "unknown selected architecture",
        lambda c: c["selection"]["models"].update(resnet50=["classification"]),
        "selection.models: 'resnet50' is not one of",
    ),
    ("path in name", lambda c: c["maps"].update({"../evil": c["maps"]["bars1"]}), "maps: '../evil' does not match"),
    (
        "unknown texture",
        lambda c: c["maps"]["bars1"].update(textures=["gravel"]),
        "maps.bars1.textures: unknown texture",
    ),
    ("no train map", lambda c: [m.update(role="test") for m in c["maps"].values()], "no map has role 'train'"),
    (
        "ranked by validation maps without one",
        lambda c: c["maps"].pop("ridges"),
        "selection.criterion: validation_maps, but no map has role 'validation'",
    ),
    ("travmap of unknown map", lambda c: c["travmap"].update(maps=["nowhere"]), "travmap.maps: unknown map"),
    (
        "path on a map without a travmap",
        lambda c: c["travmap"].update(paths={"nowhere": {"start": [0, 0], "goal": [1, 1]}}),
        "travmap.paths.nowhere: not a map of travmap.maps",
    ),
    (
        "path without a goal",
        lambda c: c["travmap"].update(paths={c["travmap"]["maps"][0]: {"start": [0, 0]}}),
        "travmap.paths.bars1.goal: required but missing",
    ),
    (
        "path to nowhere",
        lambda c: c["travmap"].update(paths={c["travmap"]["maps"][0]: {"start": [0, 0], "goal": [float("nan"), 1]}}),
        "travmap.paths.bars1.goal: [nan, 1] is not a finite point",
    ),
    (
        "unknown param of a recipe",
        lambda c: c["maps"]["bars1"]["params"].update(bogus=1),
        "config key maps.bars1.params: unknown params ['bogus'] for kind 'bars'",
    ),
    (
        "unknown recipe inside a composite",
        lambda c: c["maps"]["bars1"].update(kind="composite", params={"recipes": {"lava": {}}}),
        "config key maps.bars1.params: composite: unknown recipe 'lava'",
    ),
    (
        "unknown param of a composite's recipe",
        lambda c: c["maps"]["bars1"].update(kind="composite", params={"recipes": {"slope": {"bogus": [1, 2]}}}),
        "config key maps.bars1.params: composite recipe 'slope': unknown params ['bogus']",
    ),
]


@pytest.mark.parametrize("name,edit,message", CASES, ids=[c[0] for c in CASES])
def test_bad_config_names_the_key(config, name, edit, message):
    with pytest.raises(ConfigError) as error:
        validate_config(broken(config, edit), SCHEMA)
    assert message in str(error.value)
    assert "\n" not in str(error.value)


def test_the_catalogues_come_from_the_registries(config, monkeypatch):
    from traversability import models, terrain

    schema = load_yaml(SCHEMA)
    assert "enum" not in schema["properties"]["maps"]["additionalProperties"]["properties"]["kind"]
    assert "enum" not in schema["properties"]["training"]["properties"]["architecture"]
    # a new recipe and a new architecture are valid config without an edit of the schema
    monkeypatch.setitem(terrain.RECIPES, "lava", terrain.bars)  # takes bars1's params
    monkeypatch.setitem(models.ARCHITECTURES, "tiny-net", models.ARCHITECTURES["microresnet-3x3"])
    edited = broken(
        config, lambda c: (c["maps"]["bars1"].update(kind="lava"), c["training"].update(architecture="tiny-net"))
    )
    validated = validate_config(edited, SCHEMA)
    assert validated["maps"]["bars1"]["kind"] == "lava"
    assert validated["training"]["architecture"] == "tiny-net"
    validate_config(broken(config, lambda c: c["maps"]["bars1"].update(kind="dem", params={})), SCHEMA)  # a file kind
    for kind in ("eroded", "scree", "terraces", "ditches", "kerbs", "stairs"):  # past the thesis
        validate_config(broken(config, lambda c, kind=kind: c["maps"]["bars1"].update(kind=kind, params={})), SCHEMA)
    mix = {"recipes": {"slope": {"height": [0.3, 1.2], "feature_size": [3, 6]}, "scree": {}}, "cells": 2}
    validate_config(broken(config, lambda c: c["maps"]["bars1"].update(kind="composite", params=mix)), SCHEMA)


def test_a_dem_maps_bad_crop_fails_at_dag_build_naming_its_key(config):
    dem = {"kind": "dem", "height": 0.5, "role": "test", "runs": 2, "max_time": 2}
    bad = broken(config, lambda c: c["maps"].update(quarry={**dem, "params": {"crop": [100, 400, 100, 250]}}))
    with pytest.raises(ConfigError, match=r"config key maps\.quarry\.params\.crop must be .* of the 344 x 403 DEM"):
        validate_config(bad, SCHEMA)
    bad = broken(config, lambda c: c["maps"].update(quarry={**dem, "params": {"source": "alps"}}))
    with pytest.raises(ConfigError, match=r"config key maps\.quarry\.params\.source: unknown DEM 'alps'"):
        validate_config(bad, SCHEMA)


def test_good_config_gets_defaults(config):
    validated = validate_config(config, SCHEMA)
    assert validated["maps"]["bars1"]["spawns"] == ["random"]
    assert validated["simulation"]["rate"] == 50


def test_yaml_is_read_safely(tmp_path):
    evil = tmp_path / "evil.yaml"
    evil.write_text("x: !!python/object/apply:os.system ['echo pwned']\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_yaml(evil)


def test_seeds_are_stable_and_distinct():
    assert derive_seed(1, "terrain", "a") == derive_seed(1, "terrain", "a")
    assert derive_seed(1, "terrain", "a") != derive_seed(1, "terrain", "b")
    assert derive_seed(1, "terrain", "a") != derive_seed(2, "terrain", "a")


def test_terrain_view_holds_only_what_terrain_uses(config):
    view = terrain_view(validate_config(config, SCHEMA), "bars1")
    assert not {"runs", "role", "max_time", "spawns", "textures"} & set(view)


def test_snakemake_reports_a_bad_config_in_one_line(tmp_path, config):
    workdir = copy_workflow(tmp_path)
    bad = broken(config, lambda c: c["maps"]["bars1"].update(kind="lava"))
    (workdir / "bad.yaml").write_text(yaml.safe_dump(bad))
    result = snakemake(workdir, "-n", "results/report.html", "--configfile", "bad.yaml", check=False)
    assert result.returncode != 0
    output = result.stdout + result.stderr
    assert "Invalid configuration: config key maps.bars1.kind: 'lava' is not one of" in output
    assert "Traceback" not in output


def test_tuple_and_texture_names_round_trip():
    assert tuple_id("bars1", "none", "random") == "bars1-none-random"
    assert parse_tuple_id(tuple_id("bars1", "grass", "grid")) == ("bars1", "grass", "grid")
    assert texture_id("bars1", "none") == "bars1-none"
    assert parse_texture_id(texture_id("steps_2", "rocks")) == ("steps_2", "rocks")


def test_a_per_tuple_file_names_its_tuple():
    """The stem before the first '.': a table and its run table name the same tuple."""
    for path in ("results/labels/bars1-none-random.parquet", "runs/bars1-none-random.runs.parquet"):
        assert tuple_of_file(path) == ("bars1", "none", "random")
    assert tuple_of_file(Path("/x/y.z/bars1-none-random.npy")) == ("bars1", "none", "random")


@pytest.mark.parametrize(
    ("parse", "name", "pattern"),
    [
        (parse_tuple_id, "bars1-none", "{map}-{texture}-{spawn}"),
        (parse_tuple_id, "bars1-none-random-extra", "{map}-{texture}-{spawn}"),
        (parse_texture_id, "bars1", "{map}-{texture}"),
        (parse_texture_id, "bars1-none-random", "{map}-{texture}"),
    ],
)
def test_a_name_of_the_wrong_parts_is_a_clear_error(parse, name, pattern):
    with pytest.raises(ValueError, match=re.escape(f"'{name}' is not a {pattern} name")):
        parse(name)


def test_a_file_not_named_by_a_tuple_is_an_input_error():
    with pytest.raises(InputError, match=r"maps/bars1-none\.npz: not a per-tuple file"):
        tuple_of_file("maps/bars1-none.npz")


PRESETS = ["config.yaml"] + sorted(f"configs/{p.name}" for p in (ROOT / "configs").glob("*.yaml"))


@pytest.mark.parametrize("preset", PRESETS)
def test_every_preset_is_a_valid_config_with_robots_that_parse(preset):
    from traversability.robots import parse_robots

    config = load_yaml(ROOT / preset)
    if "maps" not in config:  # a fragment of entries to copy: checked inside config.yaml
        config = {**load_yaml(ROOT / "config.yaml"), **config}
    validated = validate_config(config, SCHEMA)
    assert parse_robots(validated)
