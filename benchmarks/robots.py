"""Simulation speed per robot kind, side by side in one run: the real-time factor per core of
the generated legged robot (Krock, the reference), the generated wheeled robot (Pioneer 3-AT)
and two real robots' URDFs of pybullet_data driven through config (Clearpath's Husky with
``wheels``, Unitree's A1 with a trot ``gait``: ``configs/pybullet_data_robots.yaml``), and the
Husky whose wheels collide as spheres (``wheel_collision: sphere``), on the same terrain.

Run: python benchmarks/robots.py [--robots krock pioneer husky husky_spheres a1] [--runs 4] [--max-time 10]
                                 [--terrain bumps] [--height 0.10] [--rounds 2]

Each robot walks or drives ``--runs`` runs of ``--max-time`` s from spawns spread over a
10 x 10 m map at 2 cm/px (``--terrain`` of :mod:`traversability.terrain`: bumps of 10 cm by
default, the default config's bumps1; ``flat`` for flat ground), with the default config's
physics (250 Hz, 15 solver iterations, poses at 50 Hz). The real-time factor is simulated
seconds (the runs' recorded time plus their settling) over the CPU seconds of this process
spent running them (``time.process_time``: pybullet's DIRECT client steps in-process, so this
is one core's work whatever else the machine runs), best of ``--rounds`` rounds taken in
turns; loading the terrain and the robot, paid once per simulation job, is given apart. It prints each
robot's factor, its ratio to Krock's, how far it went and how its runs ended.
"""

from __future__ import annotations

import argparse
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pybullet
import yaml

from traversability import robots, terrain
from traversability.simulation import Physics, World, physics_spec

ROOT = Path(__file__).resolve().parents[1]
RESOLUTION = 0.02
SIZE = 10.0  # m


def descriptions() -> dict:
    """The robots' config entries: the two generated kinds and pybullet_data's examples."""
    examples = yaml.safe_load((ROOT / "configs" / "pybullet_data_robots.yaml").read_text())["robots"]
    spheres = {**examples["husky"], "wheel_collision": "sphere"}
    return {
        "krock": {"kind": "generated_legged"},
        "pioneer": {"kind": "generated_wheeled"},
        **examples,
        "husky_spheres": spheres,
    }


def spawns(runs: int) -> list[tuple[float, float, float]]:
    """``runs`` spawns facing east on a column of the map's west half: every run has room."""
    ys = np.linspace(-3.5, 3.5, runs)
    return [(-3.0, float(y), 0.0) for y in ys]


def time_robot(robot, heights, physics: Physics, runs: int, max_time: float) -> dict:
    """One round: CPU seconds, simulated seconds, distance forward and the runs' endings."""
    cpu = time.process_time()
    simulated, distance, endings = 0.0, [], []
    with World(heights, RESOLUTION, robot.body, physics) as world:
        built = time.process_time() - cpu
        for x, y, yaw in spawns(runs):
            poses, status, reason = world.run(x, y, yaw, max_time, robot.controller)
            simulated += poses[-1, 0] + physics.settle_time
            distance.append(poses[-1, 1] - poses[0, 1])
            endings.append(reason or status)
    return {
        "cpu": time.process_time() - cpu,
        "build": built,
        "simulated": simulated,
        "distance": float(np.mean(distance)),
        "endings": endings,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", nargs="+", default=["krock", "pioneer", "husky", "husky_spheres", "a1"])
    parser.add_argument("--runs", type=int, default=4)
    parser.add_argument("--max-time", type=float, default=10.0)
    parser.add_argument("--terrain", default="bumps")
    parser.add_argument("--height", type=float, default=0.10)
    parser.add_argument("--rounds", type=int, default=2)
    args = parser.parse_args()
    known = descriptions()
    unknown = [name for name in args.robots if name not in known]
    if unknown:
        parser.error(f"unknown robot(s) {', '.join(unknown)}: one of {', '.join(known)}")
    chosen = {name: robots.parse_robot(name, known[name]) for name in args.robots}
    pixels = int(round(SIZE / RESOLUTION))
    heights = getattr(terrain, args.terrain)((pixels, pixels), RESOLUTION, 0, args.height).astype(np.float32)
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    physics = physics_spec(config["simulation"])
    print(f"pybullet {pybullet.getAPIVersion()}; {args.terrain} of {args.height:g} m on {SIZE:g} x {SIZE:g} m")
    print(f"{args.runs} runs of {args.max_time:g} s per robot, best of {args.rounds} rounds, one core each")
    best: dict[str, dict] = {}
    for _ in range(args.rounds):
        for name, robot in chosen.items():
            result = time_robot(robot, heights, physics, args.runs, args.max_time)
            factor = result["simulated"] / (result["cpu"] - result["build"])
            if name not in best or factor > best[name]["factor"]:
                best[name] = {**result, "factor": factor}
    reference = best.get("krock", next(iter(best.values())))["factor"]
    reference_name = "krock" if "krock" in best else next(iter(best))
    print(
        f"\n{'robot':10s} {'kind':17s} {'real-time factor':>17s} {'/ ' + reference_name:>9s} "
        f"{'CPU s':>7s} {'load CPU s':>11s} {'mean forward m':>15s}  endings"
    )
    for name, result in best.items():
        endings = ", ".join(f"{n} {e}" for e, n in sorted(Counter(result["endings"]).items()))
        print(
            f"{name:10s} {chosen[name].kind:17s} {result['factor']:17.1f} {result['factor'] / reference:9.2f} "
            f"{result['cpu'] - result['build']:7.1f} {result['build']:11.2f} {result['distance']:15.2f}  {endings}"
        )


if __name__ == "__main__":
    main()
