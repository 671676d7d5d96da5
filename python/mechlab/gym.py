"""A Gymnasium environment: the arm, its grasp closed on a handle, is to open the
mechanism by moving its virtual configuration q_v (``controller.strategy =
"external"``). Needs the ``gym`` extra (``pip install ./python[gym]``).

Observation (Box, 3n + 10 floats, all what the robot senses): measured ``q`` (n),
``qd`` (n), ``q_v - q`` (n), the tool pose ``[x, y, z, qw, qx, qy, qz]`` (7) and the
estimated tool force (J^T)^+ K (q_v - q) (3). Action (Box in [-1, 1]^n): the change
of q_v per action, times ``max_step`` [rad], held for ``frame_skip`` control steps.
Reward: the opening gained per action over ``stop.opening``, plus 1 when the run
opens and -1 when it is aborted or diverges (those end the episode: terminated); a
timeout truncates it.

``reset(seed=...)`` draws a new scene from ``mechlab generate``'s laws (the classes
``kinds``), unless the environment was given a scene file.
"""

import gymnasium
import numpy as np
from gymnasium import spaces

from ._mechlab import Simulation, generate_scene, load_scene

__all__ = ["OpenMechanism"]

EXTERNAL = {"controller.strategy": "external"}
BUNDLED_JOINTS = 7


class OpenMechanism(gymnasium.Env):
    metadata = {"render_modes": []}

    def __init__(self, scene=None, kinds=None, overrides=None, frame_skip=10, max_step=0.002):
        self._path = scene
        self._kinds = list(kinds) if kinds else None
        self._overrides = {**(overrides or {}), **EXTERNAL}
        if frame_skip < 1:
            raise ValueError(f"frame_skip must be at least 1, not {frame_skip}")
        if not max_step > 0:
            raise ValueError(f"max_step must be positive, not {max_step}")
        self.frame_skip = int(frame_skip)
        self.max_step = float(max_step)
        self._scene = load_scene(scene, overrides=self._overrides) if scene is not None else None
        n = self._scene.joint_count if self._scene is not None else BUNDLED_JOINTS
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(3 * n + 10,), dtype=np.float64)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(n,), dtype=np.float64)
        self.sim = None

    def _observation(self):
        sim = self.sim
        q = sim.q
        return np.concatenate([q, sim.qd, sim.q_v - q, sim.tcp, sim.force_estimated])

    def _info(self):
        info = {"opening": self.sim.opening, "outcome": self.sim.outcome, "scene": self.scene.name}
        if self.sim.done:
            info["summary"] = self.sim.summary()
        return info

    @property
    def scene(self):
        """The scene of the current episode."""
        return self._scene

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        if self._path is None:
            draw = int(self.np_random.integers(0, 2**32))
            self._scene = generate_scene(draw, 0, kinds=self._kinds, overrides=self._overrides)
        self.sim = Simulation(self._scene)
        self._target = self._scene.stop_opening
        return self._observation(), self._info()

    def step(self, action):
        if self.sim is None:
            raise RuntimeError("reset() first")
        action = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        q_v = np.clip(self.sim.q_v + self.max_step * action, self.sim.lower_limits, self.sim.upper_limits)
        before = self.sim.opening
        self.sim.set_q_v(q_v)
        self.sim.step(self.frame_skip)
        reward = (self.sim.opening - before) / self._target
        outcome = self.sim.outcome
        if outcome == "opened":
            reward += 1.0
        elif outcome in ("aborted", "diverged"):
            reward -= 1.0
        terminated = outcome in ("opened", "aborted", "diverged")
        truncated = outcome == "timeout"
        return self._observation(), float(reward), terminated, truncated, self._info()


gymnasium.register(id="mechlab/OpenMechanism-v0", entry_point="mechlab.gym:OpenMechanism")
