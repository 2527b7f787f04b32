"""The simulated robot fitted to recorded runs: a CMA-ES search of its physical parameters.

A fit frees some numbers of a robot's ``robots:`` entry (:class:`Parameter`: a key of the
entry, dotted for a nested one such as ``controller.force``, its range, linear or log scale)
and searches them for the values whose simulated runs match the robot's recorded ones
(:mod:`traversability.reference_runs`) on the same maps:

- each candidate drives, on every fit map, some of the recorded runs again from their own
  first pose (x, y, yaw) for as long as they lasted (at most ``max_time``), and its poses are
  read at the recorded run's own times (:func:`simulate_runs_like`), so that both go through
  the same label rule row for row;
- its score (:func:`score`, lower is better) is, averaged over the maps, a weighted sum
  (:data:`WEIGHTS`, ``fit.weights``) of the Wasserstein distance between the recorded and
  simulated advancements (over the rule's threshold), the differences of the traversable
  shares and of the stall and flip rates, and the Wasserstein distance between the heading's
  turns over the label's window (over :data:`HEADING_SCALE`; weight 0 by default);
- the optimiser is CMA-ES (``cmaes``, CyberAgent's, the one optuna uses) on the parameters
  scaled to [0, 1]; a round's state (the optimiser and what it asked) is a pickle, the next
  round's proposal reads it and the round's scores (:func:`propose`), so the files are the
  state and the same seed gives the same rounds;
- the result (:func:`finish`) is the best candidate scored, each parameter's uncertainty
  (CMA-ES's final standard deviation, and the spread of the best candidates), and a
  ``robots:`` entry of the fitted robot (:func:`fitted_entry`).
"""

from __future__ import annotations

import copy
import logging
import math
import pickle
from dataclasses import dataclass

import numpy as np
import pandas as pd

from . import frames
from . import reference_runs as rr
from .errors import ConfigError, InputError

log = logging.getLogger(__name__)

# the robot entry's keys a fit may free, by kind (dotted: a key of a nested mapping)
FREE = {
    "generated_wheeled": (
        "friction",
        "lateral_friction",
        "inertia_scale",
        "mass",
        "speed",
        "traction_noise",
        "traction_period",
        "wheel_force",
        "wheel_share",
        "contact_stiffness",
        "contact_damping",
    ),
    "generated_legged": ("foot_friction", "mass", "motor_torque", "motor_speed", "gait.frequency"),
    "urdf": ("friction", "mass", "controller.speed", "controller.force", "controller.frequency"),
}
# defaults of the keys an entry may leave out (robots.parse_robot's)
DEFAULTS = {
    "generated_wheeled": {
        "friction": 1.0,
        "lateral_friction": 1.0,
        "inertia_scale": 1.0,
        "mass": 12.0,
        "speed": 0.15,
        "traction_noise": 0.0,
        "traction_period": 0.2,
        "wheel_force": 10.0,
        "wheel_share": 0.25,
    },
    "generated_legged": {"foot_friction": 1.0},
    "urdf": {"controller.force": 10.0, "controller.speed": 0.15},
}


@dataclass(frozen=True)
class Parameter:
    """One freed key of the robot's entry: its range [low, high] and scale."""

    name: str
    low: float
    high: float
    log: bool = False

    def value(self, u: float) -> float:
        """The value at ``u`` in [0, 1] of the range."""
        u = min(max(float(u), 0.0), 1.0)
        if self.log:
            return math.exp(math.log(self.low) + u * (math.log(self.high) - math.log(self.low)))
        return self.low + u * (self.high - self.low)

    def unit(self, value: float) -> float:
        """``value``'s place in [0, 1] of the range (clipped)."""
        if self.log:
            u = (math.log(value) - math.log(self.low)) / (math.log(self.high) - math.log(self.low))
        else:
            u = (value - self.low) / (self.high - self.low)
        return min(max(u, 0.0), 1.0)

    def scale(self, value: float) -> float:
        """d value / d u at ``value``: turns a spread in [0, 1] into the parameter's units."""
        return value * (math.log(self.high) - math.log(self.low)) if self.log else self.high - self.low


def parameters(spec: dict, kind: str, key: str) -> list[Parameter]:
    """The :class:`Parameter` list of a fit's ``parameters`` mapping (name -> {range: [low,
    high], log: bool}) for a robot of ``kind``; one ConfigError naming the key at fault."""
    if not spec:
        raise ConfigError(f"config key {key}: at least one parameter to free required")
    out = []
    for name, values in spec.items():
        where = f"{key}.{name}"
        if name not in FREE[kind]:
            raise ConfigError(f"config key {where}: not a parameter of kind {kind} (known: {', '.join(FREE[kind])})")
        low, high = values["range"]
        log = bool(values.get("log", False))
        if not 0 <= low < high or (log and low <= 0):
            raise ConfigError(f"config key {where}.range: [{low}, {high}] must rise from >= 0 (> 0 on a log scale)")
        out.append(Parameter(name, float(low), float(high), log))
    return out


def _get(entry: dict, name: str, kind: str):
    node = entry
    for part in name.split("."):
        if not isinstance(node, dict) or part not in node:
            return DEFAULTS.get(kind, {}).get(name)
        node = node[part]
    return node


def with_values(entry: dict, values: dict) -> dict:
    """A copy of the robot ``entry`` with ``values`` (name -> number, dotted names nested)."""
    entry = copy.deepcopy(entry)
    for name, value in values.items():
        node = entry
        *parents, last = name.split(".")
        for part in parents:
            node = node.setdefault(part, {})
        node[last] = float(value)
    return entry


def initial_unit(entry: dict, space: list[Parameter]) -> np.ndarray:
    """The robot's own values in [0, 1] (a URDF's mass: the file's; the middle of a range where
    the entry has none)."""
    kind = entry.get("kind", "generated_legged")
    own = [_get(entry, p.name, kind) for p in space]
    for i, p in enumerate(space):
        if own[i] is None and kind == "urdf" and p.name == "mass":  # the file's own mass
            from .robots import parse_robot, robot_urdf, urdf_mass

            own[i] = urdf_mass(robot_urdf(parse_robot("fit", copy.deepcopy(entry)).body))
    return np.asarray([0.5 if v is None else p.unit(float(v)) for p, v in zip(space, own)])


# -- simulating a candidate ------------------------------------------------------------------


def chosen_runs(frame: pd.DataFrame, count: int | None, seed: int) -> list[int]:
    """``count`` of the recorded runs of ``frame`` (all when None or more), drawn by ``seed``:
    every candidate of a fit drives the same runs (common random numbers)."""
    runs = sorted(frame["run"].unique())
    if count is None or count >= len(runs):
        return runs
    return sorted(np.random.default_rng(seed).choice(runs, size=count, replace=False).tolist())


def simulate_runs_like(world, controller, recorded: pd.DataFrame, max_time: float | None = None) -> pd.DataFrame:
    """Each recorded run of ``recorded`` driven again in ``world`` from its first pose, for
    as long as it lasted (at most ``max_time`` s), the simulated poses read at its own times
    (linear interpolation, yaw unwrapped): a table of :data:`reference_runs.COLUMNS` with the
    recorded runs' numbers and times, ending where the simulated run ended (flipped over,
    left the map). The robot's time of a row is its ``clock`` (:func:`reference_runs.with_clock`;
    without one, its ``t`` from the run's first row)."""
    parts = []
    for run, poses in recorded.groupby("run", sort=False):
        t = poses["t"].to_numpy()
        elapsed = _elapsed(poses).to_numpy(dtype=float)
        duration = float(elapsed[-1] if max_time is None else min(elapsed[-1], max_time))
        first = poses.iloc[0]
        simulated, _, _ = world.run(float(first["x"]), float(first["y"]), float(first["yaw"]), duration, controller)
        roll, pitch, yaw = frames.quaternion_to_euler(*simulated[:, 4:8].T)
        keep = elapsed <= min(duration, simulated[-1, 0]) + 1e-9
        at = elapsed[keep]
        columns = {"run": run, "t": t[keep]}
        for name, values in (("x", simulated[:, 1]), ("y", simulated[:, 2]), ("z", simulated[:, 3])):
            columns[name] = np.interp(at, simulated[:, 0], values)
        for name, values in (("roll", roll), ("pitch", pitch), ("yaw", np.unwrap(yaw))):
            columns[name] = np.interp(at, simulated[:, 0], values)
        columns["clock"] = at
        parts.append(pd.DataFrame(columns))
    return pd.concat(parts, ignore_index=True)[[*rr.COLUMNS, "clock"]]


def _elapsed(frame: pd.DataFrame) -> pd.Series:
    """The robot's time of each row of ``frame`` from its run's first row: its ``clock``
    (:func:`reference_runs.with_clock`), else its logged ``t`` as with_clock reads it."""
    return (frame if "clock" in frame else rr.with_clock(frame, None))["clock"]


def truncated_like(recorded: pd.DataFrame, simulated: pd.DataFrame, max_time: float | None) -> pd.DataFrame:
    """The recorded runs of ``simulated`` cut to the ``max_time`` seconds (of the robot's
    clock) the fit drove."""
    recorded = recorded[recorded["run"].isin(simulated["run"].unique())]
    if max_time is None:
        return recorded
    return recorded[_elapsed(recorded) <= max_time + 1e-9]


# the terms of a candidate's distance on one map (:func:`compare`) and their default weights:
# the heading's turn is left out unless a config weighs it (fit.weights)
WEIGHTS = {"advancement": 1.0, "heading_change": 0.0, "share": 1.0, "stall_rate": 1.0, "flip_rate": 1.0}
HEADING_SCALE = 0.1  # rad: the heading term is the turns' Wasserstein distance over this


def weights_of(spec: dict | None) -> dict:
    """:data:`WEIGHTS` updated by a fit's ``weights`` (None or {}: the defaults)."""
    return {**WEIGHTS, **{k: float(v) for k, v in (spec or {}).items()}}


def compare(recorded: pd.DataFrame, simulated: pd.DataFrame, rule: rr.LabelRule, weights: dict | None = None) -> dict:
    """Recorded against simulated runs of one map: each's summary (:func:`reference_runs.map_summary`),
    :func:`score`'s terms, and their sum ``distance`` weighted by ``weights`` (:func:`weights_of`)."""
    from scipy.stats import wasserstein_distance

    summaries = {"recorded": rr.map_summary(recorded, rule), "simulated": rr.map_summary(simulated, rule)}
    a, b = rr.advancements(recorded, rule), rr.advancements(simulated, rule)
    terms = {}
    for name, scale in (("advancement", rule.threshold), ("heading_change", HEADING_SCALE)):
        terms[name] = float(wasserstein_distance(a[name], b[name])) / scale if len(a) and len(b) else 1.0
    for name in ("share", "stall_rate", "flip_rate"):
        r, s = summaries["recorded"][name], summaries["simulated"][name]
        terms[name] = abs(r - s) if math.isfinite(r) and math.isfinite(s) else 1.0
    weights = weights_of(weights)
    return {**summaries, "terms": terms, "distance": float(sum(weights[k] * v for k, v in terms.items()))}


def score(comparisons: dict) -> float:
    """A candidate's score: the mean over maps of :func:`compare`'s distance (lower is better)."""
    return float(np.mean([c["distance"] for c in comparisons.values()]))


# -- the optimiser ---------------------------------------------------------------------------


def propose(previous: dict | None, scores: list[float] | None, space: list[Parameter], settings: dict, start):
    """One round of CMA-ES: the optimiser's state after the previous round (None: the first
    round, from ``start`` in [0, 1] with ``settings``' sigma, population and seed) told that
    round's ``scores``, and asked the next candidates. Returns (state, candidates): the state
    to pickle (:func:`save_state`), and per candidate its place in [0, 1] and its values."""
    import cmaes

    if previous is None:
        optimizer = cmaes.CMA(
            mean=np.asarray(start, dtype=float),
            sigma=float(settings["sigma"]),
            bounds=np.asarray([[0.0, 1.0]] * len(space)),
            seed=int(settings["seed"]),
            population_size=int(settings["population"]),
        )
    else:
        optimizer = previous["optimizer"]
        asked = previous["asked"]
        if scores is None or len(scores) != len(asked):
            raise InputError(
                f"the round's scores ({0 if scores is None else len(scores)}) are not its {len(asked)} candidates"
            )
        optimizer.tell([(np.asarray(u), float(s)) for u, s in zip(asked, scores)])
    # cmaes leaves its random generator out of a pickle (an unpickled one draws from a fresh,
    # unseeded one): every round reseeds it from the seed and the round, so that the rounds are
    # the same whether they ran in one process or each from the files of the last
    optimizer.reseed_rng(int(settings["seed"]) * 1000 + int(optimizer.generation))
    asked = [optimizer.ask() for _ in range(optimizer.population_size)]
    candidates = [
        {"candidate": i, "unit": [float(v) for v in u], "values": {p.name: p.value(v) for p, v in zip(space, u)}}
        for i, u in enumerate(asked)
    ]
    return {"optimizer": optimizer, "asked": [u.tolist() for u in asked]}, candidates


def save_state(state: dict, path) -> None:
    from .io import atomic_path

    with atomic_path(path) as tmp, open(tmp, "wb") as stream:
        pickle.dump(state, stream, protocol=4)


def load_state(path) -> dict:
    try:
        with open(path, "rb") as stream:
            return pickle.load(stream)
    except (OSError, pickle.UnpicklingError, EOFError) as error:
        raise InputError(f"{path}: not an optimiser state of the fit ({error})") from None


def uncertainty(state: dict, space: list[Parameter], best: dict, candidates: list[dict], top: int = 5) -> dict:
    """Per parameter, in its units: CMA-ES's final standard deviation (sigma times the root of
    the covariance's diagonal, in [0, 1], scaled at the best value) and the standard deviation
    of the ``top`` best-scored candidates' values."""
    optimizer = state["optimizer"]
    spread_unit = float(optimizer._sigma) * np.sqrt(np.diag(optimizer._C))  # cmaes keeps them so
    ranked = sorted(candidates, key=lambda c: c["score"])[:top]
    out = {}
    for i, p in enumerate(space):
        value = best["values"][p.name]
        out[p.name] = {
            "cma_std": float(spread_unit[i] * p.scale(value)),
            "top_std": float(np.std([c["values"][p.name] for c in ranked])),
            "top": int(len(ranked)),
        }
    return out


def finish(state: dict, rounds: list[list[dict]], space: list[Parameter]) -> dict:
    """The fit's result from every round's scored candidates (dicts with round, candidate,
    values and score): the best, its values, their uncertainty and the scores by round."""
    everyone = [c for round_ in rounds for c in round_]
    best = min(everyone, key=lambda c: (c["score"], c["round"], c["candidate"]))
    return {
        "best": {k: best[k] for k in ("round", "candidate", "score", "values")},
        "uncertainty": uncertainty(state, space, best, everyone),
        "scores": [[float(c["score"]) for c in round_] for round_ in rounds],
        "parameters": [{"name": p.name, "low": p.low, "high": p.high, "log": p.log} for p in space],
    }


def fitted_entry(entry: dict, values: dict, digits: int = 4) -> dict:
    """The ``robots:`` entry of the fitted robot: ``entry`` with ``values`` to ``digits``
    significant digits (a label threshold of the entry is kept)."""
    rounded = {name: float(f"{value:.{digits}g}") for name, value in values.items()}
    return with_values(entry, rounded)


def agreement(recorded: dict, simulated: dict, maps) -> dict:
    """The agreement of the traversable shares of ``maps`` (name -> share, recorded and
    simulated): Spearman's rank correlation (NaN under 2 maps or for constant shares) and the
    mean absolute difference."""
    from scipy.stats import spearmanr

    maps = [m for m in maps if m in recorded and m in simulated]
    a = np.asarray([recorded[m] for m in maps])
    b = np.asarray([simulated[m] for m in maps])
    rho = math.nan
    if len(maps) >= 2 and np.ptp(a) > 0 and np.ptp(b) > 0:
        rho = float(spearmanr(a, b).statistic)
    return {
        "maps": list(maps),
        "spearman": rho,
        "mean_abs_difference": float(np.mean(np.abs(a - b))) if maps else math.nan,
    }


def drive_maps(entry: dict, name: str, maps: dict, recorded: dict, physics, max_time=None, runs=None, seed: int = 0):
    """The robot of ``entry`` (a ``robots:`` entry named ``name``) driving, on each map of
    ``maps`` (map -> (heights, resolution, holes)), ``runs`` of its recorded runs (map ->
    frame; None: all) again (:func:`simulate_runs_like`). Returns map -> (recorded runs cut
    as driven, simulated runs)."""
    from .robots import parse_robot
    from .simulation import World

    robot = parse_robot(name, dict(entry))
    out = {}
    for map_name, (heights, resolution, holes) in maps.items():
        frame = recorded[map_name]
        chosen = frame[frame["run"].isin(chosen_runs(frame, runs, seed))]
        with World(heights, resolution, robot.body, physics, holes=holes) as world:
            simulated = simulate_runs_like(world, robot.controller, chosen, max_time)
        out[map_name] = (truncated_like(chosen, simulated, max_time), simulated)
    return out


# -- the config -----------------------------------------------------------------------------


def fitted_name(robot: str, spec: dict) -> str:
    """The fitted robot's name: ``fit.name``, else ``{robot}_fitted``."""
    return spec["fit"].get("name") or f"{robot}_fitted"


def check_reference_runs(config: dict) -> None:
    """The cross-references of ``reference_runs`` (after the schema): robots and maps that
    exist, poses in a CRS only on file maps, fit maps among the runs' maps, parameters of the robot's kind, the label rule, and
    a fitted name that is no robot's already. One ConfigError naming the key."""
    for robot, spec in (config.get("reference_runs") or {}).items():
        key = f"reference_runs.{robot}"
        if robot not in config["robots"]:
            raise ConfigError(f"config key {key}: not a robot of robots ({', '.join(config['robots'])})")
        for name, runs in spec["runs"].items():
            if name not in config["maps"]:
                raise ConfigError(f"config key {key}.runs.{name}: not a map of maps")
            if runs.get("crs") is not None and config["maps"][name].get("kind") != "file":
                raise ConfigError(
                    f"config key {key}.runs.{name}.crs: map {name} is of kind "
                    f"{config['maps'][name].get('kind')!r}; only a file map (a GeoTIFF) has a CRS"
                )
        for name in spec["fit"]["maps"]:
            if name not in spec["runs"]:
                raise ConfigError(f"config key {key}.fit.maps: {name!r} has no recorded runs in {key}.runs")
        kind = config["robots"][robot].get("kind", "generated_legged")
        parameters(spec["fit"]["parameters"], kind, f"{key}.fit.parameters")
        rr.label_rule(spec.get("label"), f"{key}.label")


def fit_settings(spec: dict) -> dict:
    """What the proposal rule needs of a fit: the optimiser's settings."""
    return {k: spec["fit"][k] for k in ("rounds", "population", "sigma", "seed")}


# -- the jobs of rules/fit.smk (scripts/fit_*.py unpack snakemake and call these) ----------


def _map(path):
    from .io import load_heightmap, load_holes

    heights, resolution = load_heightmap(path)
    return heights, resolution, load_holes(path)


def reference_job(poses, topic, heightmap, output, crs: str | None = None, row_period: float | None = None) -> None:
    """Rule fit_reference: one map's recorded runs read, converted from ``crs`` when they are
    in one (:func:`reference_runs.crs_to_world`; None: in the map's world frame), checked
    against its extent, and timed by the robot's clock (:func:`reference_runs.with_clock`:
    ``row_period`` s a row, None: the logged times)."""
    from . import frames
    from .io import write_parquet
    from .raster import load_georeference

    heights, resolution, _ = _map(heightmap)
    to_world = None
    if crs is not None:
        georeference = load_georeference(heightmap)

        def to_world(frame, path):
            return rr.crs_to_world(frame, path, crs, georeference, heights.shape, resolution)

    extent = frames.map_extent(heights.shape, resolution)
    runs = rr.read_runs(poses, extent, topic, to_world)
    hint = rr.clock_hint(runs) if row_period is None else None
    if hint:
        log.warning("%s: %s", ", ".join(map(str, [poses] if isinstance(poses, str) else poses)), hint)
    write_parquet(rr.with_clock(runs, row_period), output)


def propose_job(state_path, candidate_paths, space_spec, settings, entry, state_out, candidates_out) -> None:
    """Rule fit_propose: round r's candidates from round r-1's state and scores (none: round 0)."""
    from .io import read_json, write_json

    kind = entry.get("kind", "generated_legged")
    space = parameters(space_spec, kind, "fit.parameters")
    previous = load_state(state_path) if state_path else None
    scores = [read_json(path)["score"] for path in candidate_paths] if state_path else None
    state, candidates = propose(previous, scores, space, settings, initial_unit(entry, space))
    save_state(state, state_out)
    write_json(candidates, candidates_out)


def candidate_job(
    candidates, index, entry, name, heightmaps, references, physics, rule, runs, max_time, seed, output, weights=None
):
    """Rule fit_candidate: one candidate's recorded runs driven again on the fit maps, scored
    with the terms' ``weights`` (:func:`weights_of`)."""
    from .io import read_json, read_parquet, write_json

    candidate = read_json(candidates)[int(index)]
    maps = {m: _map(path) for m, path in heightmaps.items()}
    recorded = {m: read_parquet(path) for m, path in references.items()}
    driven = drive_maps(with_values(entry, candidate["values"]), name, maps, recorded, physics, max_time, runs, seed)
    comparisons = {m: compare(r, s, rule, weights) for m, (r, s) in driven.items()}
    write_json({**candidate, "score": score(comparisons), "maps": comparisons}, output)


def finish_job(state_path, round_paths, space_spec, entry, name, output, robot_out) -> None:
    """Rule fit_finish: the best candidate of every round, its uncertainty, the fitted robot."""
    import yaml

    from .io import atomic_path, read_json, write_json

    space = parameters(space_spec, entry.get("kind", "generated_legged"), "fit.parameters")
    rounds = [[{**read_json(p), "round": r} for p in paths] for r, paths in enumerate(round_paths)]
    state = load_state(state_path)
    state["optimizer"].tell([(np.asarray(c["unit"]), float(c["score"])) for c in rounds[-1]])
    result = finish(state, rounds, space)
    fitted = fitted_entry(entry, result["best"]["values"])
    write_json({**result, "name": name, "entry": fitted}, output)
    with atomic_path(robot_out) as tmp, open(tmp, "w") as stream:
        stream.write(f"# the robot fitted to recorded runs (rule fit_finish): add with --configfile {robot_out}\n")
        yaml.safe_dump({"robots": {name: fitted}}, stream, sort_keys=True)


def evaluate_job(entry, name, heightmap, reference, physics, rule, runs, seed, output, summary) -> None:
    """Rule fit_evaluate: every recorded run (or ``runs`` of them) of one map driven again in
    full by the robot before or after the fit; the simulated poses and the comparison."""
    from .io import read_parquet, write_json, write_parquet

    recorded = read_parquet(reference)
    cut, simulated = drive_maps(entry, name, {"map": _map(heightmap)}, {"map": recorded}, physics, None, runs, seed)[
        "map"
    ]
    write_parquet(simulated, output)
    write_json(compare(cut, simulated, rule), summary)


def fitted_robot(path) -> dict:
    """The entry of a fitted robot file (fit_finish's robot.yaml)."""
    import yaml

    with open(path) as stream:
        robots = yaml.safe_load(stream)["robots"]
    return next(iter(robots.values()))


HISTOGRAM_BINS = np.linspace(-0.05, 0.20, 51)  # m of advancement


def summary_job(fit_path, references, before, after, fit_maps, rule, output) -> None:
    """Rule fit_summary: per map the recorded, before and after shares, failures and
    advancement histograms; the agreement measures on the fit and held-out maps."""
    from .io import read_json, read_parquet, write_json

    result = read_json(fit_path)
    maps = {}
    for m in references:
        recorded = read_parquet(references[m])
        entry = {"fit": m in fit_maps}
        for label, frame in (("recorded", recorded),) + tuple(
            (k, read_parquet(v[m])) for k, v in (("before", before), ("after", after))
        ):
            values = rr.advancements(frame, rule)["advancement"].clip(HISTOGRAM_BINS[0], HISTOGRAM_BINS[-1])
            entry[label] = {
                **rr.map_summary(frame, rule),
                "histogram": np.histogram(values, HISTOGRAM_BINS)[0].tolist(),
            }
        maps[m] = entry
    held_out = [m for m in maps if not maps[m]["fit"]]
    fitted = [m for m in maps if maps[m]["fit"]]
    recorded = {m: maps[m]["recorded"]["share"] for m in maps}
    agreement_ = {
        when: {
            group: agreement(recorded, {m: maps[m][when]["share"] for m in maps}, names)
            for group, names in (("fit", fitted), ("held_out", held_out), ("all", list(maps)))
        }
        for when in ("before", "after")
    }
    write_json(
        {**result, "maps": maps, "agreement": agreement_, "bins": HISTOGRAM_BINS.tolist(), "threshold": rule.threshold},
        output,
    )
