"""The step-wise simulator and the landing environment on it."""

import math

import numpy as np
import pytest

import looming
from looming.env import LandingEnv


def test_the_simulator_falls_under_gravity_compensated_zero_input_as_a_double_integrator():
    sim = looming.Simulator("fig3")
    z0, dt = sim.height, sim.dt
    for _ in range(50):
        sim.step(-0.5)
    t = 50 * dt
    assert sim.t == pytest.approx(t)
    # fig3's vehicle is an ideal double integrator: Z = Z0 - a t² / 2.
    assert sim.height == pytest.approx(z0 - 0.5 * 0.5 * t * t, rel=1e-9)
    assert sim.divergence == pytest.approx(sim.velocity / sim.height, rel=1e-9)


def test_a_proportional_divergence_controller_lands_softly_in_the_environment():
    env = LandingEnv("fig3", setpoint=-0.3)
    observation, info = env.reset(seed=1)
    assert observation.dtype == np.float32 and observation.shape == (2,)
    total, steps = 0.0, 0
    while True:
        divergence = float(observation[0])
        # The paper's Eq. 2 (kp = 2), which only approaches the ground
        # exponentially, then the trim lowered until contact.
        if info["t"] < 12.0:
            action = [2.0 * (-0.3 - divergence)]
        else:
            action = [-0.5]
        observation, reward, terminated, truncated, info = env.step(action)
        total += reward
        steps += 1
        if terminated or truncated:
            break
    assert terminated, info
    time_s, speed_mps = info["touchdown"]
    assert speed_mps < 0.5 and time_s > 1.0
    assert math.isfinite(total) and total < 0.0
    # After reset the episode starts again from the scenario's state.
    observation, info = env.reset(seed=1)
    assert info["t"] == 0.0 and info["touchdown"] is None


def test_bad_actions_and_settings_are_refused():
    sim = looming.Simulator("fig3")
    with pytest.raises(looming.InvalidInputError):
        sim.step(float("nan"))
    with pytest.raises(ValueError):
        LandingEnv("fig3", setpoint=0.2)
    with pytest.raises(looming.LoomingError):
        looming.Simulator("no-such-scenario")


def test_the_autopilot_flies_the_simulator_as_looming_simulate_does():
    """The scenario's loop on the step-wise simulator lands like the
    simulator's own run of the same scenario (ideal sensor: same numbers)."""
    reference = looming.simulate("fig3")["runs"][0]
    autopilot = looming.Autopilot("fig3")
    sim = looming.Simulator("fig3")
    accels = []
    while sim.touchdown is None and sim.t < sim.duration - 1e-9:
        command = autopilot.on_sample(sim.t, sim.divergence)
        accels.append(command.accel)
        sim.step(command.accel)
    n = min(len(accels), len(reference["trace"]["accel_cmd"]), 200)
    assert n > 100
    np.testing.assert_allclose(accels[:n], reference["trace"]["accel_cmd"][:n], rtol=1e-9, atol=1e-12)
    with pytest.raises(looming.InvalidInputError):
        autopilot.on_sample(0.0, -0.1)  # time does not increase
