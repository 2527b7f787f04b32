"""A run replayed to one of its poses and branched from there (repeatability under way):
the World's :meth:`~Branches.branch` and :meth:`~Branches.nudge`."""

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
        for ``dt`` seconds once per nudge, each time from the state the replay reached.

        ``nudges``: (dx, dy, dyaw) in metres and radians added to the base's position and
        heading at ``at``, one branch each; the joints, the gait phase and the base's linear
        and angular velocity (turned by dyaw with the base) are kept. The replay is the run
        of :meth:`run` step for step, so it reaches the pose that the run recorded at ``at``
        bit for bit; the branches start from pybullet's saved state, which it restores
        closely but not exactly, so that even a zero nudge walks on a little differently
        from the run. Each branch is checked as :meth:`run` checks a walk.

        Returns a dict: ``pose`` (t, x, y, z, qx, qy, qz, qw) reached at ``at``;
        ``advancements`` (one per nudge, metres: the displacement over ``dt`` projected on
        the heading at the start of the branch), NaN where the branch failed, left the map
        or the replay itself did not reach ``at``; ``reasons``, one per nudge: why its
        advancement is NaN, empty where it is not.
        """
        nudges = [tuple(map(float, n)) for n in nudges]
        phys = self.physics
        limits = self._limits()
        self._start(x, y, yaw, gait)
        start, steps = int(round(at * phys.rate)), int(round(dt * phys.rate))
        for i in range(start):
            self._step(i / phys.rate, gait)
        position, orientation = self.pose()
        pose = np.array([start / phys.rate, *position, *orientation])
        advancements = np.full(len(nudges), np.nan)
        if not np.all(np.isfinite(pose)):
            return {"pose": pose, "advancements": advancements, "reasons": [f"replay: {NON_FINITE}"] * len(nudges)}
        reasons = [""] * len(nudges)
        state = self._call(pybullet.saveState)
        try:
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
                    advancements[k] = (previous[0] - first[0]) * math.cos(heading) + (
                        previous[1] - first[1]
                    ) * math.sin(heading)
        finally:
            self._call(pybullet.removeState, state)
        return {"pose": pose, "advancements": advancements, "reasons": reasons}
