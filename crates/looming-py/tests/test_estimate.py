"""looming.Ekf and looming.estimate: exactly `looming estimate`."""

import math

import numpy as np
import pytest

import looming
from conftest import cli_error, numbers, read_csv_columns

COLUMNS = ["t", "height", "velocity", "innovation", "var_height", "cov_height_velocity", "var_velocity"]


def oscillation(samples=200, dt=0.02, seed=5):
    """An oscillating hover Z = 1.5 + 0.25 sin(πt) with noisy divergence,
    every fifth measurement missing (NaN), and the true acceleration."""
    rng = np.random.default_rng(seed)
    t = np.arange(samples) * dt
    z = 1.5 + 0.25 * np.sin(np.pi * t)
    vz = 0.25 * np.pi * np.cos(np.pi * t)
    accel = -0.25 * np.pi**2 * np.sin(np.pi * t)
    divergence = vz / z + rng.normal(0.0, 0.01, samples)
    divergence[::5] = np.nan
    return t, divergence, accel, z


def write_measurements(path, t, divergence, accel):
    lines = ["t,divergence,accel"]
    for tk, dk, ak in zip(t, divergence, accel):
        tk, dk, ak = float(tk), float(dk), float(ak)
        lines.append(f"{tk!r},{'' if math.isnan(dk) else repr(dk)},{ak!r}")
    path.write_text("\n".join(lines) + "\n")


@pytest.mark.parametrize(
    "options, flags",
    [
        ({}, []),
        (
            {"height0": 1.0, "velocity0": 0.1, "var_height0": 2.0, "var_velocity0": 0.5, "q": 0.04, "r": 4e-4},
            ["--height0", "1", "--velocity0", "0.1", "--var-height0", "2", "--var-velocity0", "0.5", "--q", "0.04", "--r", "4e-4"],
        ),
        ({"filter": "ekf-bias", "height_floor": 0.05}, ["--filter", "ekf-bias", "--height-floor", "0.05"]),
        ({"update_iterations": 5, "height0": 3.0}, ["--update-iterations", "5", "--height0", "3"]),
        ({"filter": "inverse-depth-bias"}, ["--filter", "inverse-depth-bias"]),
        ({"gate": 4.0}, ["--gate", "4"]),
    ],
    ids=["defaults", "options", "ekf-bias", "iterated", "inverse-depth-bias", "gated"],
)
def test_estimate_equals_the_cli_bit_for_bit(cli, tmp_path, options, flags):
    t, divergence, accel, _ = oscillation()
    write_measurements(tmp_path / "m.csv", t, divergence, accel)
    columns = read_csv_columns(cli("estimate", tmp_path / "m.csv", *flags).stdout)
    result = looming.estimate(t, divergence, accel, **options)
    assert list(result) == list(columns)
    for name in columns:
        assert np.array_equal(result[name], numbers(columns[name]), equal_nan=True), name
    assert np.isnan(result["innovation"][::5]).all()
    assert not np.isnan(result["innovation"][1::5]).any()


def test_ekf_steps_equal_estimate_and_converge():
    t, divergence, accel, z = oscillation(samples=400)
    whole = looming.estimate(t, divergence, accel)
    ekf = looming.Ekf(2.0)
    steps = [
        ekf.step(tk, ak, None if math.isnan(dk) else dk) for tk, dk, ak in zip(t, divergence, accel)
    ]
    for name in COLUMNS:
        values = [getattr(s, name) for s in steps]
        values = [math.nan if v is None else v for v in values]
        assert np.array_equal(values, whole[name], equal_nan=True), name
    # NaN is also "no measurement".
    again = looming.Ekf(2.0)
    for tk, dk, ak in zip(t, divergence, accel):
        again.step(tk, ak, dk)
    assert (again.height, again.velocity) == (ekf.height, ekf.velocity)
    last = steps[-1]
    assert last.accel_bias is None
    assert np.array_equal(
        last.covariance,
        [[last.var_height, last.cov_height_velocity], [last.cov_height_velocity, last.var_velocity]],
    )
    # The excitation makes the height observable: within 5 % after 4 s.
    late = t > 4.0
    assert np.max(np.abs(whole["height"][late] / z[late] - 1.0)) < 0.05


def test_arrays_of_any_numeric_type_and_lists_are_accepted():
    t, divergence, accel, _ = oscillation(samples=20)
    reference = looming.estimate(t, divergence, accel)
    as_lists = looming.estimate(list(t), list(divergence), [float(a) for a in accel])
    for name in COLUMNS:
        assert np.array_equal(reference[name], as_lists[name], equal_nan=True)
    integers = looming.estimate(np.arange(5), np.zeros(5), np.zeros(5, dtype=np.int32))
    assert integers["t"].tolist() == [0.0, 1.0, 2.0, 3.0, 4.0]


def test_bad_input_raises_value_errors_naming_the_row():
    with pytest.raises(looming.InvalidInputError, match="row 2: time 0.1 s does not increase"):
        looming.estimate([0.0, 0.2, 0.1], [0.0] * 3, [0.0] * 3)
    with pytest.raises(ValueError, match="same length, got 3, 2 and 3"):
        looming.estimate([0.0, 0.1, 0.2], [0.0] * 2, [0.0] * 3)
    with pytest.raises(ValueError, match="row 1: acceleration input inf"):
        looming.estimate([0.0, 0.1], [0.0, 0.0], [0.0, math.inf])
    with pytest.raises(ValueError, match="row 0: divergence inf"):
        looming.estimate([0.0], [math.inf], [0.0])
    with pytest.raises(ValueError, match="must be a 1-D array"):
        looming.estimate(np.zeros((2, 2)), np.zeros(2), np.zeros(2))
    with pytest.raises(ValueError, match="no samples"):
        looming.estimate([], [], [])
    ekf = looming.Ekf(2.0)
    ekf.step(1.0, 0.0, -0.1)
    with pytest.raises(looming.InvalidInputError, match="time 0.5 s does not increase"):
        ekf.step(0.5, 0.0, -0.1)
    assert ekf.step(1.5, 0.0, None).innovation is None


def test_invalid_settings_have_the_cli_message(cli, tmp_path):
    write_measurements(tmp_path / "m.csv", [0.0], [-0.1], [0.0])
    expected = cli_error(cli("estimate", tmp_path / "m.csv", "--q", "-1", check=False))
    with pytest.raises(looming.InvalidInputError) as error:
        looming.estimate([0.0], [-0.1], [0.0], q=-1.0)
    # The CLI names its flag, Python its keyword; the rest is the same.
    assert expected == "--q -1: must be at least 0 and at most 10000 m²/s⁴"
    assert str(error.value) == expected.removeprefix("--")
    with pytest.raises(looming.InvalidInputError) as error:
        looming.Ekf(2.0, var_height0=0.0)
    assert str(error.value) == "var_height0 0: must be above 0 and at most 100000000 m²"
    with pytest.raises(ValueError, match="unknown filter `kalman`"):
        looming.Ekf(2.0, filter="kalman")


def test_a_diverged_filter_is_a_looming_error_not_a_value_error():
    # A strong expansion with a large downward acceleration drives the height
    # estimate through zero: the paper's filter stops there.
    ekf = looming.Ekf(0.1, velocity0=-5.0, var_height0=1e-6, var_velocity0=1e-6)
    with pytest.raises(looming.LoomingError) as error:
        for k in range(100):
            ekf.step(k * 0.1, -50.0, None)
    assert not isinstance(error.value, ValueError)
    assert "is not positive" in str(error.value)


def test_a_gated_ekf_rejects_an_outlier_and_says_so():
    t, divergence, accel, _ = oscillation()
    divergence[50] = 1.0
    gated = looming.Ekf(1.5, gate=9.0)
    plain = looming.Ekf(1.5)
    steps = [gated.step(tk, ak, dk) for tk, dk, ak in zip(t, divergence, accel)]
    assert steps[50].rejected is True
    assert steps[0].rejected is False and steps[5].rejected is False  # no measurement at 5
    assert plain.step(0.0, 0.0, -0.1).rejected is None
    result = looming.estimate(t, divergence, accel, height0=1.5, gate=9.0)
    assert result["rejected"][50] == 1.0
    assert [s.height for s in steps] == list(result["height"])

