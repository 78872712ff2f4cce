"""Tests of the run animation (``uwsnake.plots.animation``): files, frames, artists, atomicity."""

from __future__ import annotations

import argparse
import dataclasses
import math

import matplotlib

matplotlib.use("Agg")

import imageio_ffmpeg  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from PIL import Image  # noqa: E402

from uwsnake import FullModel, LateralUndulation, Result, SnakeParams, simulate  # noqa: E402
from uwsnake.cli.animate import add_parser as add_cli  # noqa: E402
from uwsnake.control import JointPD  # noqa: E402
from uwsnake.io.rundir import write_run  # noqa: E402
from uwsnake.plots import video as animate  # noqa: E402
from uwsnake.plots.animation import SwimAnimation, animate_run, frame_indices  # noqa: E402

PAPER = SnakeParams.paper()
SMALL = (320, 240)
DURATION = 4.0


@pytest.fixture(scope="module")
def run() -> Result:
    """4 s of lateral undulation (401 samples at 100 Hz), robot starting off the origin."""
    n = PAPER.n_links
    x0 = np.zeros(2 * n + 4)
    x0[:n] = 0.4  # heading 0.4 rad
    x0[n : n + 2] = (0.3, -0.2)
    model = FullModel(PAPER)
    return simulate(model, JointPD(n, 0.01), LateralUndulation(n - 1), duration=DURATION, x0=x0)


@pytest.fixture(scope="module")
def run_dir(run, tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    write_run(run, out, plots=False)
    return out


def _expected_frames(duration: float, fps: float, speed: float) -> int:
    return math.floor(duration * fps / speed + 1e-9) + 1


def _leftovers(directory, keep: set[str]) -> list[str]:
    return sorted(p.name for p in directory.iterdir() if p.name not in keep)


# -- frame selection -----------------------------------------------------------------------


def test_frame_indices_subsample_to_fps_over_speed():
    time = np.round(np.arange(1001) * 0.01, 10)  # 10 s at 100 Hz
    assert np.array_equal(frame_indices(time, 25, speed=1.0), np.arange(0, 1001, 4))
    assert np.array_equal(frame_indices(time, 25, speed=2.0), np.arange(0, 1001, 8))
    assert np.array_equal(frame_indices(time, 10, speed=0.5), np.arange(0, 1001, 5))
    # faster than the sample rate: samples repeat, the count follows duration * fps / speed
    slow = frame_indices(time, 50, speed=0.25)
    assert slow.size == 2001 and slow[-1] == 1000 and np.all(np.diff(slow) >= 0)
    # the nearest sample is taken when the frame instants fall between samples
    assert list(frame_indices(time, 30, speed=1.0)[:4]) == [0, 3, 7, 10]
    for bad in (0, -1, float("nan"), True):
        with pytest.raises(ValueError, match="fps"):
            frame_indices(time, bad)
        with pytest.raises(ValueError, match="speed"):
            frame_indices(time, 25, speed=bad)


# -- artists -------------------------------------------------------------------------------


def test_first_frame_head_marker_is_the_head_end_at_t0(run):
    animation = SwimAnimation(run, fps=10, size=SMALL)
    ends = FullModel(run.params).link_endpoints(run.states)  # (N, n + 1, 2), tail -> head
    data = animation.artist_data(0)
    np.testing.assert_allclose(data["head"], ends[0, -1][None, :], atol=1e-12)
    np.testing.assert_allclose(data["body"], ends[0], atol=1e-12)
    np.testing.assert_allclose(data["head_link"], ends[0, -2:], atol=1e-12)
    np.testing.assert_allclose(data["cm"], run.cm_position[:1], atol=1e-12)
    assert data["time"].startswith("t =") and "0.00 s" in data["time"]
    # the head end is not the tail end: the test would notice a reversed body
    assert np.linalg.norm(ends[0, -1] - ends[0, 0]) > 1.0
    # the head marker is drawn where the artist says: the pixel there is the head's red
    column, row = (int(round(v)) for v in data["head_pixel"])
    r, g, b = (int(v) for v in animation.render(0)[row, column])
    assert r > 170 and g < 110 and b < 110, (r, g, b)


@pytest.mark.parametrize("view", ["follow", "fixed"])
def test_later_frames_show_the_sample_nearest_their_instant(run, view):
    fps, speed = 8.0, 2.0
    animation = SwimAnimation(run, fps=fps, speed=speed, size=SMALL, view=view)
    assert len(animation) == _expected_frames(DURATION, fps, speed) == 17
    ends = FullModel(run.params).link_endpoints(run.states)
    for k in (5, 16):
        index = int(np.argmin(np.abs(run.time - k * speed / fps)))
        data = animation.artist_data(k)
        np.testing.assert_allclose(data["head"][0], ends[index, -1], atol=1e-12)
        np.testing.assert_allclose(data["trail"], run.cm_position[: index + 1], atol=1e-12)
        (x0, x1), (y0, y1) = data["xlim"], data["ylim"]
        body = ends[index]
        assert x0 < body[:, 0].min() and body[:, 0].max() < x1
        assert y0 < body[:, 1].min() and body[:, 1].max() < y1
        if view == "follow":
            np.testing.assert_allclose(
                [(x0 + x1) / 2, (y0 + y1) / 2], run.cm_position[index], atol=1e-12
            )
    if view == "fixed":
        assert animation.artist_data(0)["xlim"] == animation.artist_data(16)["xlim"]


def test_trail_length_and_current_arrow(run):
    animation = SwimAnimation(run, fps=10, size=SMALL, trail=1.0)
    data = animation.frame_data(len(animation) - 1)  # t = 4 s: the trail covers 3..4 s
    assert data.trail.shape == (101, 2)
    np.testing.assert_allclose(data.trail[-1], data.cm)
    assert SwimAnimation(run, fps=10, size=SMALL, trail=0).frame_data(20).trail.shape == (1, 2)
    assert "current" not in animation.draw(0)
    drifting = dataclasses.replace(run, params=run.params.replace(current=(0.1, 0.05)))
    assert "current" in SwimAnimation(drifting, fps=10, size=SMALL).draw(0)
    with pytest.raises(ValueError, match="trail"):
        SwimAnimation(run, trail=-1.0)
    with pytest.raises(ValueError, match="view"):
        SwimAnimation(run, view="orbit")
    with pytest.raises(ValueError, match="size"):
        SwimAnimation(run, size=(321, 240))


# -- files ---------------------------------------------------------------------------------


@pytest.mark.slow
def test_mp4_is_valid_with_the_expected_frame_count(run, tmp_path):
    out = tmp_path / "swim.mp4"
    fps = 10
    assert animate_run(run, out, fps=fps, size=SMALL) == out
    data = out.read_bytes()
    assert data[4:8] == b"ftyp"
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(out))
    expected = _expected_frames(DURATION, fps, 1.0)
    assert expected == 41
    assert abs(frames - expected) <= 1
    assert seconds == pytest.approx(expected / fps, abs=1.5 / fps)
    assert _leftovers(tmp_path, {"swim.mp4"}) == []


def test_gif_is_valid_with_the_expected_frames_and_head(run, tmp_path):
    out = tmp_path / "swim.gif"
    fps, speed = 10, 2.0
    animate_run(run, out, fps=fps, speed=speed, view="fixed", size=SMALL)
    assert out.read_bytes()[:4] == b"GIF8"
    with Image.open(out) as gif:
        assert gif.size == SMALL
        assert gif.n_frames == _expected_frames(DURATION, fps, speed) == 21
        gif.seek(0)
        first = np.asarray(gif.convert("RGB"))
        assert gif.info.get("duration") == 100  # ms per frame at 10 fps
    # the head end at t0 is red in the decoded first frame of the file
    pixel = SwimAnimation(run, fps=fps, speed=speed, view="fixed", size=SMALL).artist_data(0)
    column, row = (int(round(v)) for v in pixel["head_pixel"])
    r, g, b = (int(v) for v in first[row, column])
    assert r > 170 and g < 110 and b < 110, (r, g, b)
    assert _leftovers(tmp_path, {"swim.gif"}) == []


@pytest.mark.slow
def test_run_directory_input_and_cli_default_output(run_dir, capsys):
    parser = argparse.ArgumentParser()
    add_cli(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["animate", str(run_dir), "--fps", "4", "--speed", "2"])
    assert args.func(args) == 0
    out = run_dir / "animation.mp4"
    assert str(out.resolve()) in capsys.readouterr().out
    assert out.read_bytes()[4:8] == b"ftyp"
    frames, _ = imageio_ffmpeg.count_frames_and_secs(str(out))
    assert abs(frames - _expected_frames(DURATION, 4, 2.0)) <= 1


# -- errors and atomicity ------------------------------------------------------------------


def test_errors_name_the_path(run, tmp_path):
    with pytest.raises(ValueError, match="unknown suffix") as info:
        animate_run(run, tmp_path / "swim.avi")
    assert "swim.avi" in str(info.value)
    with pytest.raises(ValueError, match="does not exist") as info:
        animate_run(tmp_path / "no-such-run", tmp_path / "swim.mp4")
    assert "no-such-run" in str(info.value)
    with pytest.raises(ValueError, match="no directory") as info:
        animate_run(run, tmp_path / "missing" / "swim.gif")
    assert "missing" in str(info.value)
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(ValueError, match="no directory"):
        animate_run(run, blocker / "swim.mp4")
    with pytest.raises(ValueError, match="too high for a GIF"):
        animate_run(run, tmp_path / "fast.gif", fps=60)
    assert _leftovers(tmp_path, {"file"}) == []


@pytest.mark.parametrize("suffix", [".mp4", ".gif"])
def test_failure_leaves_the_old_file_and_no_temporary(run, tmp_path, monkeypatch, suffix):
    out = tmp_path / f"swim{suffix}"
    out.write_bytes(b"previous")
    calls = {"n": 0}
    render = SwimAnimation.render

    def failing_render(self, k):
        calls["n"] += 1
        if calls["n"] > 5:
            raise RuntimeError("boom")
        return render(self, k)

    monkeypatch.setattr(SwimAnimation, "render", failing_render)
    with pytest.raises(RuntimeError, match="boom"):
        animate_run(run, out, fps=10, size=SMALL)
    assert calls["n"] == 6
    assert out.read_bytes() == b"previous"
    assert _leftovers(tmp_path, {out.name}) == []


def test_ffmpeg_failure_is_reported_and_cleaned_up(run, tmp_path, monkeypatch):
    monkeypatch.setattr(animate, "_mp4_options", lambda: ["-c:v", "no-such-codec", "-f", "mp4"])
    with pytest.raises(RuntimeError, match="ffmpeg failed"):
        animate_run(run, tmp_path / "swim.mp4", fps=5, size=SMALL)
    assert _leftovers(tmp_path, set()) == []
