"""looming.Pipeline on NumPy frames: layouts, errors, and the same
divergence as `looming divergence` on the same frames."""

import csv

import numpy as np
import pytest
from PIL import Image

import looming
from conftest import numbers, read_csv_columns


def load_sequence(path):
    """(t, frames) of a rendered sequence: 8-bit gray PNGs and frames.csv."""
    with open(path / "frames.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    frames = [np.asarray(Image.open(path / row["file"])) for row in rows]
    return [float(row["t"]) for row in rows], frames


def texture(seed=7, size=512):
    """A smooth random texture (uint8), FAST finds plenty of corners."""
    rng = np.random.default_rng(seed)
    coarse = rng.integers(0, 256, (size // 8, size // 8)).astype(np.float64)
    fine = np.kron(coarse, np.ones((8, 8)))
    return fine.astype(np.uint8)


def zoomed(image, scale, width=320, height=240):
    """The centre of `image` magnified by `scale` (nearest neighbour), as a
    camera sees the ground when its height falls by that factor."""
    cy, cx = image.shape[0] / 2, image.shape[1] / 2
    ys = np.clip((cy + (np.arange(height) - height / 2) / scale).astype(int), 0, image.shape[0] - 1)
    xs = np.clip((cx + (np.arange(width) - width / 2) / scale).astype(int), 0, image.shape[1] - 1)
    return np.ascontiguousarray(image[np.ix_(ys, xs)])


def as_tuple(m):
    return (m.divergence, m.corners, m.tracked, m.quality, m.t, m.dt)


def test_first_frame_has_no_divergence_and_a_descent_has_negative_divergence():
    pipeline = looming.Pipeline()
    ground = texture()
    first = pipeline.process(zoomed(ground, 1.0), 0.0)
    assert first.divergence is None
    assert first.quality == "first frame"
    assert (first.t, first.dt, first.corners, first.tracked) == (0.0, 0.0, 0, 0)
    # Height falls from 2 m to 1.96 m in 0.1 s: D = ln(1.96 / 2) / 0.1 ≈ -0.2.
    second = pipeline.process(zoomed(ground, 2.0 / 1.96), 0.1)
    assert second.quality == "good"
    assert second.tracked >= 6 and second.corners >= second.tracked
    assert second.dt == pytest.approx(0.1)
    assert second.divergence == pytest.approx(np.log(1.96 / 2.0) / 0.1, abs=0.03)
    assert "Measurement(divergence=" in repr(second)


def test_same_divergence_as_the_cli_bit_for_bit(descent_dir, cli):
    times, frames = load_sequence(descent_dir)
    assert frames[0].dtype == np.uint8 and frames[0].shape == (240, 320)
    pipeline = looming.Pipeline()
    measured = [pipeline.process(frame, t) for frame, t in zip(frames, times)][1:]
    columns = read_csv_columns(cli("divergence", descent_dir).stdout)
    python = np.array([np.nan if m.divergence is None else m.divergence for m in measured])
    assert np.array_equal(python, numbers(columns["divergence"]), equal_nan=True)
    assert [m.tracked for m in measured] == [int(c) for c in columns["tracked"]]
    assert [m.corners for m in measured] == [int(c) for c in columns["corners"]]
    assert [m.quality for m in measured] == columns["quality"]
    assert np.array_equal([m.t for m in measured], numbers(columns["t"]))
    assert np.array_equal([m.dt for m in measured], numbers(columns["dt"]))


@pytest.mark.parametrize(
    "view",
    [
        pytest.param(lambda f: f[10:230, 20:300], id="crop (row stride, read in place)"),
        pytest.param(lambda f: f.T, id="transposed (copied)"),
        pytest.param(lambda f: f[:, ::2], id="column-subsampled (copied)"),
        pytest.param(lambda f: f[::-1], id="flipped rows (copied)"),
        pytest.param(lambda f: np.asfortranarray(f), id="Fortran order (copied)"),
    ],
)
def test_any_layout_gives_the_same_result_as_its_contiguous_copy(descent_dir, view):
    times, frames = load_sequence(descent_dir)
    strided, contiguous = looming.Pipeline(), looming.Pipeline()
    for frame, t in list(zip(frames, times))[:8]:
        v = view(frame)
        copy = np.ascontiguousarray(v)
        assert as_tuple(strided.process(v, t)) == as_tuple(contiguous.process(copy, t))


def test_a_crop_is_read_in_place_not_copied(descent_dir):
    """A crop's result depends on the pixels inside the crop only: filling the
    bytes between its rows with noise must not change anything."""
    times, frames = load_sequence(descent_dir)
    a, b = looming.Pipeline(), looming.Pipeline()
    rng = np.random.default_rng(3)
    for frame, t in list(zip(frames, times))[:5]:
        noisy = frame.copy()
        noisy[:, :20] = rng.integers(0, 256, (240, 20))
        noisy[:, 300:] = rng.integers(0, 256, (240, 20))
        assert noisy[:, 20:300].strides == (320, 1)
        assert as_tuple(a.process(frame[:, 20:300], t)) == as_tuple(b.process(noisy[:, 20:300], t))


def test_wrong_dtype_and_shape_are_refused_clearly():
    pipeline = looming.Pipeline()
    frame = texture()[:240, :320]
    with pytest.raises(TypeError, match="numpy.uint8 .*got dtype float32"):
        pipeline.process(frame.astype(np.float32), 0.0)
    with pytest.raises(TypeError, match="numpy.uint8"):
        pipeline.process(frame.astype(np.uint16), 0.0)
    with pytest.raises(TypeError, match="got list"):
        pipeline.process(frame.tolist(), 0.0)
    with pytest.raises(ValueError, match="2-D array .*got 3 dimensions with shape \\[240, 320, 3\\]"):
        pipeline.process(np.stack([frame] * 3, axis=-1), 0.0)
    with pytest.raises(ValueError, match="got 1 dimensions"):
        pipeline.process(frame.ravel(), 0.0)
    with pytest.raises(looming.InvalidInputError, match="invalid image dimensions 0×240"):
        pipeline.process(np.zeros((240, 0), np.uint8), 0.0)
    # Nothing above reached the pipeline: the first good frame is the first frame.
    assert pipeline.process(frame, 0.0).quality == "first frame"


def test_time_and_size_errors_are_looming_errors_and_leave_the_pipeline_unchanged():
    pipeline = looming.Pipeline()
    ground = texture()
    pipeline.process(zoomed(ground, 1.0), 0.0)
    with pytest.raises(looming.InvalidInputError) as error:
        pipeline.process(zoomed(ground, 1.01), 0.0)
    assert isinstance(error.value, ValueError) and isinstance(error.value, looming.LoomingError)
    assert str(error.value) == "frame timestamp 0 s does not increase (previous 0 s)"
    with pytest.raises(ValueError, match="not finite"):
        pipeline.process(zoomed(ground, 1.01), float("nan"))
    with pytest.raises(ValueError, match="frame size changed from 320×240 to 160×120"):
        pipeline.process(zoomed(ground, 1.01, 160, 120), 0.1)
    assert pipeline.process(zoomed(ground, 1.01), 0.1).quality == "good"
    pipeline.reset()
    assert pipeline.process(zoomed(ground, 1.0, 160, 120), 0.0).quality == "first frame"


def test_blank_frames_give_none_not_an_error():
    pipeline = looming.Pipeline()
    blank = np.full((240, 320), 128, np.uint8)
    results = [pipeline.process(blank, k / 30) for k in range(3)]
    assert all(m.divergence is None for m in results)
    assert results[-1].quality == "textureless image"


def test_settings_are_the_vision_configs_fields_and_bad_ones_are_refused(descent_dir):
    default = looming.Pipeline().config
    assert default["min_tracks"] == 6 and default["lk"]["window_size"] == 11
    custom = looming.Pipeline(min_tracks=10, lk={"window_size": 15})
    assert custom.config["min_tracks"] == 10
    assert custom.config["lk"]["window_size"] == 15
    assert custom.config["fast"] == default["fast"]
    # Other settings, other (but still good) measurements.
    times, frames = load_sequence(descent_dir)
    results = [custom.process(frame, t) for frame, t in list(zip(frames, times))[:4]]
    assert all(m.quality == "good" for m in results[1:])
    with pytest.raises(looming.InvalidInputError, match="Pipeline settings: unknown field `no_such_setting`"):
        looming.Pipeline(no_such_setting=1)
    with pytest.raises(looming.InvalidInputError, match="Pipeline settings: .*window"):
        looming.Pipeline(lk={"window": 9})
    with pytest.raises(ValueError, match="vision pipeline settings: "):
        looming.Pipeline(lk={"levels": 0})
