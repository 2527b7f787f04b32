"""The physics solver's iterations (``simulation.solver_iterations``) and its time step
(``simulation.timestep``), side by side in one run: the simulation's speed and the labels it
gives, per setting.

Run: python benchmarks/solver_iterations.py [--iterations 50 30 15 10] [--timesteps 0.004 0.005]
                                            [--maps bumps2 steps1 quarry] [--runs 40] [--max-time 10]
                                            [--rounds 1]

Every pair of an iteration count and a time step is a setting (the time steps default to the
config's; each must divide the pose rate's period, 0.02 s at 50 Hz).

Each map of the default config (``config.yaml``: its recipe, seed, texture ``none``) is built as
the terrain rule builds it, and the robot of the config (Krock) walks ``--runs`` runs of
``--max-time`` s on it from ``--runs`` random spawns seeded as the spawns rule seeds the map's
random row, once per setting, the settings in turns (``--rounds`` times, so that the
machine's drift falls on each alike). For each it prints the CPU seconds of the walks
(``time.process_time``: pybullet's DIRECT client steps in-process), the real-time factor, how
the runs ended, and the labels: the share of poses (every 0.5 s from ``drop_first``) whose
advancement over ``dt`` passes the threshold, the mean advancement, and the share's spread over
runs (a bootstrap over the runs, 95 %): the chaos of the simulator makes two counts' runs part
ways within seconds, so that their labels compare as distributions, never pose by pose.
A time step changes what the gait's motors and the contacts do between two pose rows, as
fewer solver passes do: its labels are judged the same way.
"""

from __future__ import annotations

import argparse
import time
from collections import Counter
from pathlib import Path

import numpy as np

from traversability import config as configuration
from traversability.robots import robot_from_view
from traversability.simulation import World, physics_spec
from traversability.spawn import make_spawns
from traversability.terrain import make_map
from traversability.trajectory import advancement

ROOT = Path(__file__).resolve().parents[1]


def labels(poses: np.ndarray, dt: float, drop_first: float, every: float = 0.5) -> np.ndarray:
    """Advancements over ``dt`` (m) of one run's poses (t, x, y, z, qx, qy, qz, qw) every
    ``every`` seconds from ``drop_first``, NaN past the run's end left out."""
    t, x, y = poses[:, 0], poses[:, 1], poses[:, 2]
    qx, qy, qz, qw = poses[:, 4], poses[:, 5], poses[:, 6], poses[:, 7]
    yaw = np.arctan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy**2 + qz**2))
    values = advancement(t, x, y, yaw, dt)
    keep = (t >= drop_first - 1e-9) & (np.abs(np.round(t / every) * every - t) < 1e-6) & np.isfinite(values)
    return values[keep]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, nargs="+", default=[50, 30, 15, 10])
    parser.add_argument("--timesteps", type=float, nargs="+", default=None, help="s; the config's by default")
    parser.add_argument("--maps", nargs="+", default=["bumps2", "steps1", "quarry"])
    parser.add_argument("--runs", type=int, default=40)
    parser.add_argument("--max-time", type=float, default=10.0)
    parser.add_argument("--rounds", type=int, default=1)
    args = parser.parse_args()

    config = configuration.load_yaml(ROOT / "config.yaml")
    dataset = config["dataset"]
    view = {"name": "krock", **config["robots"]["krock"]}
    robot = robot_from_view(view)
    rng = np.random.default_rng(0)
    timesteps = args.timesteps or [config["simulation"]["timestep"]]
    settings = [(n, step) for step in timesteps for n in args.iterations]

    def named(setting):
        n, step = setting
        return f"{n:3d} iterations" + (f" at {step * 1000:g} ms" if len(timesteps) > 1 else "")

    rows = []
    for name in args.maps:
        spec = configuration.terrain_view(config, name)
        heights, resolution, holes, _ = make_map(spec, spec["seed"], source=f"map {name}")
        spawns = make_spawns(
            "random",
            heights,
            resolution,
            args.runs,
            config["simulation"]["spawn_margin"],
            configuration.derive_seed(config["seed"], "spawn", name, "none", "random"),
            holes=holes,
        )
        print(f"{name}: {heights.shape[1]} x {heights.shape[0]} px, {len(spawns)} spawns", flush=True)
        cpu = {setting: 0.0 for setting in settings}
        results = {}
        for _ in range(args.rounds):
            for setting in settings:
                n, step = setting
                physics = physics_spec({**config["simulation"], "solver_iterations": n, "timestep": step})
                with World(heights, resolution, robot.body, physics, holes=holes) as world:
                    start, sim, ends, runs = time.process_time(), 0.0, Counter(), []
                    for spawn in spawns.itertuples():
                        poses, status, reason = world.run(spawn.x, spawn.y, spawn.yaw, args.max_time, robot.controller)
                        sim += poses[-1, 0] + physics.settle_time
                        ends[reason or status] += 1
                        runs.append(labels(poses, dataset["dt"], dataset["drop_first"]))
                    cpu[setting] += time.process_time() - start
                results[setting] = (sim, ends, runs)
        for setting in settings:
            sim, ends, runs = results[setting]
            passed = [(r > dataset["threshold"]).astype(float) for r in runs if len(r)]
            share = np.concatenate(passed).mean()
            boot = [
                np.concatenate([passed[i] for i in rng.integers(0, len(passed), len(passed))]).mean()
                for _ in range(1000)
            ]
            low, high = np.quantile(boot, [0.025, 0.975])
            seconds = cpu[setting] / args.rounds
            rows.append(
                (name, setting, seconds, sim / seconds, share, low, high, np.concatenate(runs).mean(), dict(ends))
            )
            print(
                f"  {named(setting)}: {seconds:6.1f} CPU-s ({seconds / (cpu[settings[0]] / args.rounds):.2f} "
                f"of the first's), real-time factor {sim / seconds:5.2f}, traversable share {share:.3f} "
                f"(95 % over runs {low:.3f}-{high:.3f}), mean advancement {np.concatenate(runs).mean():.3f} m, "
                f"runs ended {dict(ends)}",
                flush=True,
            )
    print("\nall maps: CPU seconds per setting, relative to the first")
    for setting in settings:
        total = sum(r[2] for r in rows if r[1] == setting)
        first = sum(r[2] for r in rows if r[1] == settings[0])
        print(f"  {named(setting)}: {total:7.1f} CPU-s, {total / first:.2f}")


if __name__ == "__main__":
    main()
