"""How a robot's settings move its agreement with recorded runs, without a fit: the recorded
runs of a fit config driven again with the robot entry changed by each ``--set``, side by
side, and the traversable shares, the mean |share difference| over the maps and, with
``--tilt``, the advancement, share and heading turn by the recorded poses' tilt.

Run from the project root (the fit configs name ``../shared/...``):

    python benchmarks/reference_probe.py --runs 12 \\
        --set '{}' --set '{"traction_noise": 0.5}' --set '{"lateral_friction": 0.1, "inertia_scale": 30}'

Each ``--set`` is a JSON mapping of the robot entry's keys (those of ``fit.FREE``); ``{}`` is
the entry as the config has it. Every setting drives the same ``--runs`` recorded runs per map
(all of them with ``--runs 0``), drawn by ``--seed`` as a fit draws them, from their own first
poses, for ``--max-time`` s. A share over 12 runs varies by 0.07-0.09 between draws of 12
recorded runs: give ``--runs 0`` (50 a map, about 3 minutes a setting on one core) before
ranking settings that differ by less.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import pandas as pd

from traversability import config as cfg
from traversability import fit, frames, terrain
from traversability import reference_runs as rr
from traversability.simulation import physics_spec

ROOT = Path(__file__).resolve().parents[1]
TILT_BINS = (0.0, 0.03, 0.08, 0.15, 0.3, np.pi)


def recorded_runs(spec: dict, extent) -> dict[str, pd.DataFrame]:
    """Map -> the recorded runs of a ``reference_runs`` entry, timed by the robot's clock."""
    out = {}
    for name, runs in spec["runs"].items():
        frame = rr.read_runs([runs["poses"]], extent[name], runs.get("topic"))
        out[name] = rr.with_clock(frame, runs.get("row_period"))
    return out


def by_tilt(recorded: pd.DataFrame, simulated: pd.DataFrame, rule: rr.LabelRule) -> pd.DataFrame:
    """Per bin of the recorded pose's tilt (hypot of roll and pitch) at a window's start: the
    windows, their median advancement, share traversable and median turn, recorded and simulated."""
    rows = []
    # the tilt of the recorded pose where each window starts: the bins mean the same ground
    tilt = recorded.assign(tilt=np.hypot(recorded["roll"], recorded["pitch"]))[["run", "t", "tilt"]]
    for source, frame in (("recorded", recorded), ("simulated", simulated)):
        labelled = rr.advancements(frame, rule)
        labelled = labelled.merge(tilt, on=["run", "t"], how="inner")
        groups = labelled.groupby(pd.cut(labelled["tilt"], TILT_BINS), observed=True)
        for interval, group in groups:
            rows.append(
                {
                    "tilt (rad)": str(interval),
                    "source": source,
                    "windows": len(group),
                    "advancement (m)": group["advancement"].median(),
                    "share": group["traversable"].mean(),
                    "turn (rad)": group["heading_change"].median(),
                }
            )
    table = pd.DataFrame(rows)
    return table.pivot(index="tilt (rad)", columns="source").round(3)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--config", default=str(ROOT / "configs" / "pioneer_fit.yaml"))
    parser.add_argument("--robot", help="the reference_runs entry (default: the config's first)")
    parser.add_argument("--set", action="append", default=None, help="JSON mapping of robot keys (repeatable)")
    parser.add_argument("--maps", nargs="*", help="maps to drive (default: every map with recorded runs)")
    parser.add_argument("--runs", type=int, default=12, help="recorded runs per map (0: all)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-time", type=float, default=None, help="s per run (default: the fit's max_time)")
    parser.add_argument("--tilt", action="store_true", help="print the tables by the recorded poses' tilt")
    args = parser.parse_args()

    config = cfg.load_yaml(args.config)
    robot = args.robot or next(iter(config["reference_runs"]))
    spec = config["reference_runs"][robot]
    rule = rr.label_rule(spec.get("label"))
    entry = dict(config["robots"][robot])
    names = args.maps or list(spec["runs"])
    config.setdefault("terrain", {})
    config.setdefault("seed", 0)
    maps, extent = {}, {}
    for name in spec["runs"]:
        heights, resolution, holes, _ = terrain.make_map(cfg.terrain_view(config, name), 0, f"maps.{name}")
        maps[name] = (heights, resolution, holes)
        extent[name] = frames.map_extent(heights.shape, resolution)
    recorded = recorded_runs(spec, extent)
    physics = physics_spec(config.get("simulation"))
    max_time = args.max_time if args.max_time is not None else spec.get("fit", {}).get("max_time")
    runs = None if args.runs == 0 else args.runs

    results = []
    for setting in args.set or ["{}"]:
        changes = json.loads(setting)
        start = time.process_time()
        driven = fit.drive_maps(
            {**entry, **changes}, robot, {m: maps[m] for m in names}, recorded, physics, max_time, runs, args.seed
        )
        seconds = time.process_time() - start
        shares = {}
        for name, (rec, sim) in driven.items():
            shares[name] = (rr.map_summary(rec, rule)["share"], rr.map_summary(sim, rule)["share"])
            if args.tilt:
                print(f"\n{setting} on {name}:\n{by_tilt(rec, sim, rule).to_string()}")
        difference = float(np.mean([abs(r - s) for r, s in shares.values()]))
        results.append((setting, shares, difference, seconds))
        row = "  ".join(f"{m} {s:.2f}/{r:.2f}" for m, (r, s) in shares.items())
        print(f"{setting}: mean |share difference| {difference:.3f}  ({row}; simulated/recorded)  {seconds:.0f} CPU s")

    print("\nsetting | mean |share difference| | " + " | ".join(names))
    for setting, shares, difference, _ in results:
        print(f"{setting} | {difference:.3f} | " + " | ".join(f"{shares[m][1]:.2f}" for m in names))
    print("recorded | | " + " | ".join(f"{results[0][1][m][0]:.2f}" for m in names))


if __name__ == "__main__":
    main()
