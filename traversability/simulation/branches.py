"""A run replayed to its poses and branched from each (repeatability under way): the World's
:meth:`~Branches.branch_poses`, :meth:`~Branches.branch` (one pose) and :meth:`~Branches.nudge`."""

from __future__ import annotations

import math

import numpy as np
import pybullet

from ..krock import GaitSpec
from .checks import NON_FINITE


class Branches:
    """Replays and branches of the World (a mixin over its stepping, pose and checks)."""

    def nudge(self, dx: float, dy: float, dyaw: float) -> None:
        """Move the base by (dx, dy) metres and turn it by ``dyaw`` radians about the vertical,
        joints untouched. Moving a base in pybullet stops it: its linear and angular velocity
        are given back, turned by ``dyaw`` with it."""
        position, orientation = self.pose()
        linear, angular = self._call(pybullet.getBaseVelocity, self.body)
        roll, pitch, heading = pybullet.getEulerFromQuaternion(orientation)
        self._call(
            pybullet.resetBasePositionAndOrientation,
            self.body,
            [position[0] + dx, position[1] + dy, position[2]],
            pybullet.getQuaternionFromEuler([roll, pitch, heading + dyaw]),
        )
        c, s = math.cos(dyaw), math.sin(dyaw)
        turn = lambda v: [c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]]  # noqa: E731 - a 2-D rotation
        self._call(pybullet.resetBaseVelocity, self.body, turn(linear), turn(angular))

    def branch(self, x: float, y: float, yaw: float, gait: GaitSpec, at: float, dt: float, nudges) -> dict:
        """Replay the run spawned at (x, y, yaw) up to ``at`` seconds of gait, then walk on
        for ``dt`` seconds once per nudge, each time from the state the replay reached: one
        pose of :meth:`branch_poses`, whose text says how, and its dict."""
        return self.branch_poses(x, y, yaw, gait, [at], dt, [nudges])[0]

    def branch_poses(self, x: float, y: float, yaw: float, gait: GaitSpec, ats, dt: float, nudges) -> list[dict]:
        """Replay the run spawned at (x, y, yaw) once, up to the latest of ``ats`` (seconds of
        gait), saving pybullet's state at each; then, from each saved state, walk on for
        ``dt`` seconds once per nudge of that pose (``nudges``: one (n, 3) array per
        ``at``). One replay serves every pose of a run: the repeatability walks sample about
        three poses a run, and replaying to each anew cost as much again as their branches.

        ``nudges``: (dx, dy, dyaw) in metres and radians added to the base's position and
        heading at ``at``, one branch each; the joints, the gait phase and the base's linear
        and angular velocity (turned by dyaw with the base) are kept. The replay is the run
        of :meth:`run` step for step, never interrupted by a branch, so it reaches every
        pose that the run recorded bit for bit; the branches start from pybullet's saved
        state, which it restores closely but not exactly, so that even a zero nudge walks
        on a little differently from the run. Each branch is checked as :meth:`run` checks
        a walk.

        Returns one dict per ``at``, in their order: ``pose`` (t, x, y, z, qx, qy, qz, qw)
        reached at ``at``; ``advancements`` (one per nudge, metres: the displacement over
        ``dt`` projected on the heading at the start of the branch), NaN where the branch
        failed, left the map or the replay itself did not reach ``at``; ``reasons``, one
        per nudge: why its advancement is NaN, empty where it is not.
        """
        phys = self.physics
        if len(ats) != len(nudges):
            raise ValueError(f"branch_poses: {len(ats)} times but {len(nudges)} sets of nudges")
        nudges = [[tuple(map(float, n)) for n in pose] for pose in nudges]
        starts = [int(round(at * phys.rate)) for at in ats]
        steps = int(round(dt * phys.rate))
        limits = self._limits()
        self._start(x, y, yaw, gait)
        reached, states, out, diverged = 0, {}, [None] * len(ats), None
        try:
            for k in sorted(range(len(ats)), key=lambda k: starts[k]):
                start = starts[k]
                if diverged is None:
                    for i in range(reached, start):
                        self._step(i / phys.rate, gait)
                    reached = start  # the poses come in time order
                    position, orientation = self.pose()
                    pose = np.array([start / phys.rate, *position, *orientation])
                    if not np.all(np.isfinite(pose)):
                        diverged = pose  # the poses after it are not reached either
                if diverged is not None:
                    out[k] = {
                        "pose": np.array([start / phys.rate, *diverged[1:]]),
                        "advancements": np.full(len(nudges[k]), np.nan),
                        "reasons": [f"replay: {NON_FINITE}"] * len(nudges[k]),
                    }
                    continue
                if start not in states:
                    states[start] = (pose, self._call(pybullet.saveState))
            for k in range(len(ats)):
                if out[k] is None:
                    pose, state = states[starts[k]]
                    advancements, reasons = self._walk_branches(state, starts[k], steps, gait, nudges[k], limits)
                    out[k] = {"pose": pose, "advancements": advancements, "reasons": reasons}
        finally:
            for _, state in states.values():
                try:
                    self._call(pybullet.removeState, state)
                except pybullet.error:  # the client is gone: its states with it, and its error is raised
                    break
        return out

    def _walk_branches(self, state, start: int, steps: int, gait: GaitSpec, nudges, limits):
        """(advancements, reasons) of a walk of ``steps`` recording periods from the saved
        ``state`` (at step ``start`` of the gait) per nudge: see :meth:`branch_poses`."""
        phys = self.physics
        advancements, reasons = np.full(len(nudges), np.nan), [""] * len(nudges)
        for k, (dx, dy, dyaw) in enumerate(nudges):
            # restoring is close to, not bit for bit, the state saved (pybullet keeps no
            # solver warm start), and moving the base drops its contacts' caches too:
            # perturbations of their own, far below a centimetre, the smallest this can do
            self._call(pybullet.restoreState, state)
            if self._traction is not None:
                self._traction.forget()
            if dx or dy or dyaw:
                self.nudge(dx, dy, dyaw)
            here, turned = self.pose()
            first, heading = np.asarray(here), pybullet.getEulerFromQuaternion(turned)[2]
            previous, flipped_for, reason = first, 0, ""
            for i in range(steps):
                self._step((start + i) / phys.rate, gait)
                here, turned = self.pose()
                _, reason, flipped_for = self._verdict(here, turned, previous, flipped_for, limits)
                if reason:
                    break
                previous = here
            if reason:
                reasons[k] = reason
            else:
                moved_x, moved_y = previous[0] - first[0], previous[1] - first[1]
                advancements[k] = moved_x * math.cos(heading) + moved_y * math.sin(heading)
        return advancements, reasons
