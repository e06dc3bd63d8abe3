"""A Gymnasium-style landing environment on the looming simulator.

``LandingEnv(scenario="fig6")`` runs a scenario's vehicle and divergence
sensor (an ideal sensor, or the rendered camera through the vision
pipeline) one sample at a time; the agent is the pilot.

- observation: ``[D, dD/dt]`` as ``float32`` — the measured divergence
  (1/s, < 0 approaching) and its change per second since the last sample;
  a sample without a measurement repeats the last one (``info["measured"]``
  is then False). This is what an on-board controller sees: no height.
- action: the vertical acceleration command (m/s², > 0 up, gravity
  compensated), clipped to ``[-accel_limit, accel_limit]``.
- reward per step: ``-(D - setpoint)² · dt`` (track a constant divergence);
  at touchdown ``-touchdown_weight · max(0, speed - soft_speed)``.
- terminated at ground contact; truncated at the scenario's duration.

With ``gymnasium`` installed the class is a ``gymnasium.Env`` with
``Box`` spaces; without it, the same methods on a plain class.
"""

from __future__ import annotations

import math

import numpy as np

from ._looming import Simulator

try:  # pragma: no cover - depends on the environment
    import gymnasium as _gym

    _Base = _gym.Env
except ImportError:  # pragma: no cover
    _gym = None
    _Base = object


class LandingEnv(_Base):
    """Constant-divergence landing on the simulator, agent as the pilot."""

    metadata = {"render_modes": []}

    def __init__(
        self,
        scenario: str = "fig3",
        setpoint: float = -0.3,
        accel_limit: float = 3.0,
        soft_speed: float = 0.3,
        touchdown_weight: float = 10.0,
    ) -> None:
        if not (setpoint < 0.0 and math.isfinite(setpoint)):
            raise ValueError(f"setpoint {setpoint} 1/s must be below 0 (approaching)")
        if not (accel_limit > 0.0 and math.isfinite(accel_limit)):
            raise ValueError(f"accel_limit {accel_limit} m/s² must be above 0")
        self.scenario = scenario
        self.setpoint = setpoint
        self.accel_limit = accel_limit
        self.soft_speed = soft_speed
        self.touchdown_weight = touchdown_weight
        self.simulator = Simulator(scenario)
        self._last = (math.nan, 0.0)
        if _gym is not None:
            from gymnasium import spaces

            self.observation_space = spaces.Box(-np.inf, np.inf, shape=(2,), dtype=np.float32)
            self.action_space = spaces.Box(-accel_limit, accel_limit, shape=(1,), dtype=np.float32)

    def _observe(self) -> tuple[np.ndarray, bool]:
        divergence = self.simulator.divergence
        previous, _ = self._last
        if divergence is None:
            value = previous if math.isfinite(previous) else 0.0
            rate = self._last[1]
            measured = False
        else:
            value = divergence
            rate = 0.0 if not math.isfinite(previous) else (value - previous) / self.simulator.dt
            measured = True
        self._last = (value, rate)
        return np.array([value, rate], dtype=np.float32), measured

    def _info(self, measured: bool) -> dict:
        return {
            "t": self.simulator.t,
            "height": self.simulator.height,
            "velocity": self.simulator.velocity,
            "measured": measured,
            "touchdown": self.simulator.touchdown,
        }

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Starts a new landing; returns ``(observation, info)``."""
        if _gym is not None:
            super().reset(seed=seed)
        self.simulator.reset(seed)
        self._last = (math.nan, 0.0)
        observation, measured = self._observe()
        return observation, self._info(measured)

    def step(self, action):
        """Flies ``action`` for one sample; returns ``(observation, reward,
        terminated, truncated, info)``."""
        accel = float(np.clip(np.asarray(action, dtype=np.float64).reshape(-1)[0],
                              -self.accel_limit, self.accel_limit))
        self.simulator.step(accel)
        observation, measured = self._observe()
        touchdown = self.simulator.touchdown
        reward = -((float(observation[0]) - self.setpoint) ** 2) * self.simulator.dt
        terminated = touchdown is not None
        if terminated:
            reward -= self.touchdown_weight * max(0.0, touchdown[1] - self.soft_speed)
        truncated = not terminated and self.simulator.t >= self.simulator.duration
        return observation, reward, terminated, truncated, self._info(measured)
