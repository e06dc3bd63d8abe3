"""looming.divergence(path): the CLI's columns, bit for bit, and its errors."""

import shutil
import subprocess

import numpy as np
import pytest
from PIL import Image

import looming
from conftest import cli_error, numbers, read_csv_columns

NUMBER_COLUMNS = ["t", "divergence", "divergence_filtered", "dt", "divergence_true"]


def assert_same_as_cli(result, cli_csv):
    columns = read_csv_columns(cli_csv)
    assert list(result) == list(columns)
    for name in NUMBER_COLUMNS:
        if name in columns:
            assert result[name].dtype == np.float64
            assert np.array_equal(result[name], numbers(columns[name]), equal_nan=True), name
    for name in ("corners", "tracked"):
        assert result[name].dtype == np.int64
        assert result[name].tolist() == [int(c) for c in columns[name]]
    assert result["quality"].tolist() == columns["quality"]


def test_a_rendered_descent_equals_the_cli_bit_for_bit(descent_dir, cli):
    result = looming.divergence(descent_dir)
    assert_same_as_cli(result, cli("divergence", descent_dir).stdout)
    assert len(result["t"]) == 30  # 31 frames, one row per pair
    # Sanity on the numbers themselves: D = -0.3 1/s.
    assert np.nanmax(np.abs(result["divergence"] - result["divergence_true"])) < 0.03


def test_without_frames_csv_fps_gives_the_times(descent_dir, cli, tmp_path):
    folder = tmp_path / "no_index"
    shutil.copytree(descent_dir, folder)
    (folder / "frames.csv").unlink()
    result = looming.divergence(str(folder), fps=10.0)
    assert_same_as_cli(result, cli("divergence", folder, "--fps", "10").stdout)
    assert "divergence_true" not in result
    assert np.allclose(result["dt"], 0.1)


def test_frames_without_texture_are_nan_with_their_reason(cli, tmp_path):
    folder = tmp_path / "blank"
    folder.mkdir()
    lines = ["file,t"]
    for k in range(4):
        Image.fromarray(np.full((120, 160), 90, np.uint8)).save(folder / f"f{k}.png")
        lines.append(f"f{k}.png,{k * 0.05}")
    (folder / "frames.csv").write_text("\n".join(lines) + "\n")
    result = looming.divergence(folder)
    assert_same_as_cli(result, cli("divergence", folder).stdout)
    assert np.isnan(result["divergence"]).all()
    assert np.isnan(result["divergence_filtered"]).all()
    assert set(result["quality"].tolist()) <= {
        "too few corners in the previous frame",
        "textureless image",
    }


def test_errors_have_the_cli_messages(cli, tmp_path):
    missing = tmp_path / "missing"
    with pytest.raises(looming.FileError) as error:
        looming.divergence(missing)
    assert isinstance(error.value, OSError) and isinstance(error.value, looming.LoomingError)
    assert str(error.value) == cli_error(cli("divergence", missing, check=False))

    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / "frames.csv").write_text("file,t\na.png,0\nb.png,zero\n")
    with pytest.raises(looming.InvalidInputError) as error:
        looming.divergence(broken)
    assert isinstance(error.value, ValueError)
    assert str(error.value) == cli_error(cli("divergence", broken, check=False))
    assert "line 3" in str(error.value)


def test_a_video_equals_the_cli_on_the_same_file(descent_dir, cli, tmp_path):
    """A lossless H.264 encoding of the descent: the same columns as the CLI
    reading the same file (CI installs ffmpeg; the CLI reads video with it)."""
    video = tmp_path / "descent.mkv"
    subprocess.run(
        ["ffmpeg", "-loglevel", "error", "-framerate", "30", "-i", str(descent_dir / "frame_%05d.png"),
         "-c:v", "libx264", "-qp", "0", "-pix_fmt", "gray", str(video)],
        check=True,
    )
    result = looming.divergence(video)
    assert_same_as_cli(result, cli("divergence", video).stdout)
    assert "divergence_true" not in result
    assert len(result["t"]) == 30
    # Lossless: the frames are the PNGs', so the scale change per pair D·dt
    # is theirs; only the times differ (the container keeps milliseconds).
    frames = looming.divergence(descent_dir)
    assert np.allclose(result["t"], frames["t"], atol=1e-3)
    scale_video = result["divergence"] * result["dt"]
    scale_frames = frames["divergence"] * frames["dt"]
    assert np.allclose(scale_video, scale_frames, rtol=1e-9, atol=0.0)
