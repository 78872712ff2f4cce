"""Tests of the run figures (``uwsnake.plots.figures``): figure structure, atomic saving."""

from __future__ import annotations

import dataclasses
import math
import os

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from uwsnake import FullModel, LateralUndulation, Result, SnakeParams, simulate  # noqa: E402
from uwsnake.control import JointPD  # noqa: E402
from uwsnake.plots import figures as plots  # noqa: E402

PAPER = SnakeParams.paper()
N_JOINTS = PAPER.n_links - 1
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def run() -> Result:
    """A short closed-loop run of the paper's robot (5 s, 501 samples)."""
    model = FullModel(PAPER)
    return simulate(model, JointPD(PAPER.n_links, 0.01), LateralUndulation(N_JOINTS), duration=5.0)


@pytest.fixture(scope="module")
def run_with_ideal(run: Result) -> Result:
    """The run with synthetic ``y_id`` / ``u_id`` signals, as an L1 controller logs them."""
    signals = {"y_id": run.joint_references * 0.9, "u_id": run.torques + 0.01}
    return dataclasses.replace(run, signals=signals)


@pytest.fixture(autouse=True)
def _no_pyplot_leak():
    before = plt.get_fignums()
    yield
    assert plt.get_fignums() == before


def _lines(ax, gid: str) -> list:
    return [line for line in ax.get_lines() if line.get_gid() == gid]


def _synthetic(heading: np.ndarray, time: np.ndarray, params: SnakeParams = PAPER, **kw) -> Result:
    """A Result whose links are all at angle ``heading`` (so its heading is exactly that)."""
    n = params.n_links
    states = np.zeros((time.size, 2 * n + 4))
    states[:, :n] = heading[:, None]
    fields = {
        "time": time,
        "states": states,
        "torques": np.zeros((time.size, n - 1)),
        "joint_references": None,
        "heading_references": None,
        "signals": {},
        "params": params,
        "sample_time": float(time[1] - time[0]),
    }
    fields.update(kw)
    return Result(**fields)


# -- joint panels ---------------------------------------------------------------------------


def test_joint_angles_one_panel_per_joint(run):
    fig = plots.plot_joint_angles(run)
    assert isinstance(fig, Figure)
    assert len(fig.axes) == N_JOINTS
    for j, ax in enumerate(fig.axes, start=1):
        assert ax.get_title() == f"joint {j}"
        assert [line.get_gid() for line in ax.get_lines()] == ["measured", "reference"]
        (measured,) = _lines(ax, "measured")
        np.testing.assert_array_equal(measured.get_ydata(), run.joint_angles[:, j - 1])
        (reference,) = _lines(ax, "reference")
        np.testing.assert_array_equal(reference.get_ydata(), run.joint_references[:, j - 1])
        assert reference.get_color() == "k" and reference.get_linestyle() == "--"


def test_joint_angles_subset_and_default_ideal_overlay(run_with_ideal):
    fig = plots.plot_joint_angles(run_with_ideal, joints=[2, 5, 7])
    assert len(fig.axes) == 3
    assert [ax.get_title() for ax in fig.axes] == ["joint 2", "joint 5", "joint 7"]
    for j, ax in zip((2, 5, 7), fig.axes, strict=True):
        (ideal,) = _lines(ax, "overlay:ideal")
        np.testing.assert_array_equal(ideal.get_ydata(), run_with_ideal.signals["y_id"][:, j - 1])
        assert ideal.get_color() == "C1" and ideal.get_linestyle() == ":"
    assert len(fig.legends) == 1
    # explicit overlays replace the defaults; {} means none
    assert all(
        len(ax.get_lines()) == 2
        for ax in plots.plot_joint_angles(run_with_ideal, [1], overlays={}).axes
    )
    extra = {
        "a": np.zeros_like(run_with_ideal.joint_angles),
        "b": np.ones_like(run_with_ideal.joint_angles),
    }
    (ax,) = plots.plot_joint_angles(run_with_ideal, 3, overlays=extra).axes
    assert [line.get_gid() for line in ax.get_lines()] == [
        "measured",
        "reference",
        "overlay:a",
        "overlay:b",
    ]


@pytest.mark.parametrize("joints", [0, N_JOINTS + 1, [1, 99], [], [1.5], True])
def test_bad_joints_are_rejected(run, joints):
    with pytest.raises(ValueError, match="joint"):
        plots.plot_joint_angles(run, joints=joints)


def test_bad_overlay_shape_is_rejected(run):
    with pytest.raises(ValueError, match="overlay 'x' has shape"):
        plots.plot_torques(run, overlays={"x": np.zeros((3, N_JOINTS))})


def test_torques_panels_and_overlay(run, run_with_ideal):
    fig = plots.plot_torques(run)
    assert len(fig.axes) == N_JOINTS
    # one series (the start-up peaks beyond the steady band are marked, gid "clipped")
    assert all(len(ax.get_lines()) - len(_lines(ax, "clipped")) == 1 for ax in fig.axes)
    assert not fig.legends  # one series: no legend needed
    np.testing.assert_array_equal(fig.axes[3].get_lines()[0].get_ydata(), run.torques[:, 3])
    fig = plots.plot_torques(run_with_ideal, joints=[4])
    (ax,) = fig.axes
    (ideal,) = _lines(ax, "overlay:ideal")
    np.testing.assert_array_equal(ideal.get_ydata(), run_with_ideal.signals["u_id"][:, 3])
    assert "N m" in fig.get_supylabel()


def test_joint_detail(run_with_ideal):
    r = run_with_ideal
    fig = plots.plot_joint_detail(r, 2)
    top, bottom = fig.axes
    assert [line.get_gid() for line in top.get_lines()] == [
        "measured",
        "reference",
        "overlay:ideal",
    ]
    drawn = [line.get_gid() for line in bottom.get_lines() if line.get_gid() != "clipped"]
    assert drawn == ["measured", "overlay:ideal"]
    np.testing.assert_array_equal(top.get_lines()[0].get_ydata(), r.joint_angles[:, 1])
    np.testing.assert_array_equal(top.get_lines()[2].get_ydata(), r.signals["y_id"][:, 1])
    np.testing.assert_array_equal(bottom.get_lines()[0].get_ydata(), r.torques[:, 1])
    np.testing.assert_array_equal(bottom.get_lines()[1].get_ydata(), r.signals["u_id"][:, 1])
    assert "rad" in top.get_ylabel() and "N m" in bottom.get_ylabel()
    assert "[s]" in bottom.get_xlabel()
    with pytest.raises(ValueError, match="joint"):
        plots.plot_joint_detail(r, 0)


# -- trajectory -----------------------------------------------------------------------------


def _check_bodies(result: Result, fig: Figure, indices: np.ndarray) -> None:
    (ax,) = fig.axes
    expected = FullModel(result.params).link_endpoints(result.states[indices])
    bodies, head_links, heads = _lines(ax, "body"), _lines(ax, "head_link"), _lines(ax, "head")
    assert len(bodies) == len(head_links) == len(heads) == len(indices)
    for body, link, head, points in zip(bodies, head_links, heads, expected, strict=True):
        assert len(body.get_xdata()) == result.n_links + 1
        np.testing.assert_allclose(body.get_xydata(), points)
        np.testing.assert_allclose(link.get_xydata(), points[-2:])
        np.testing.assert_allclose(head.get_xydata(), points[-1:])
    assert ax.get_aspect() == 1.0
    (path,) = _lines(ax, "cm_path")
    np.testing.assert_allclose(path.get_xydata(), result.cm_position)
    (start,) = _lines(ax, "start")
    np.testing.assert_allclose(start.get_xydata(), result.cm_position[:1])
    assert "[m]" in ax.get_xlabel() and "[m]" in ax.get_ylabel()


def test_trajectory_n_bodies(run):
    fig = plots.plot_trajectory(run, n_bodies=4)
    _check_bodies(run, fig, np.array([0, 167, 333, 500]))
    assert not [c for c in fig.axes[0].texts if c.get_gid() == "current"]


def test_trajectory_body_every(run):
    fig = plots.plot_trajectory(run, body_every=1.0)
    _check_bodies(run, fig, np.arange(0, 501, 100))  # t = 0, 1, ..., 5 s


@pytest.mark.parametrize("kw", [{"body_every": 0.0}, {"body_every": -1.0}, {"n_bodies": 0}])
def test_trajectory_bad_sampling(run, kw):
    with pytest.raises(ValueError):
        plots.plot_trajectory(run, **kw)


def test_trajectory_current_arrow():
    t = np.linspace(0.0, 2.0, 21)
    params = PAPER.replace(current=(0.0, -0.05))
    r = _synthetic(np.zeros_like(t), t, params)
    (ax,) = plots.plot_trajectory(r, n_bodies=2).axes
    (arrow,) = [c for c in ax.texts if c.get_gid() == "current"]
    # the arrow points along the current (tail at xytext, an offset in points, head at xy)
    offset = np.asarray(arrow.xyann)
    assert offset[1] > 0 and abs(offset[0]) < 1e-9
    assert any("0.05 m/s" in c.get_text() for c in ax.texts)


# -- heading and CM velocity ----------------------------------------------------------------


def test_heading_running_mean_of_a_sine_is_zero():
    period, dt = 4.0, 0.01
    t = np.arange(0.0, 20.0 + dt / 2, dt)
    r = _synthetic(0.3 * np.sin(2 * math.pi * t / period), t)
    (ax,) = plots.plot_heading(r, running_mean_period=period).axes
    (heading,) = _lines(ax, "measured")
    np.testing.assert_allclose(heading.get_ydata(), r.heading, atol=1e-15)
    (mean,) = _lines(ax, "running_mean")
    centre, value = mean.get_xdata(), mean.get_ydata()
    window = round(period / dt)
    assert len(value) == t.size - window + 1
    np.testing.assert_allclose(value, 0.0, atol=1e-9)
    # centred: the first window covers [0, period - dt]
    np.testing.assert_allclose(centre[0], (period - dt) / 2)
    np.testing.assert_allclose(np.diff(centre), dt)
    assert "rad" in ax.get_ylabel() and "[s]" in ax.get_xlabel()


def test_heading_running_mean_tracks_an_offset():
    t = np.arange(0.0, 10.0, 0.05)
    r = _synthetic(0.2 + 0.1 * np.cos(2 * math.pi * t / 2.0), t)
    (ax,) = plots.plot_heading(r, running_mean_period=2.0).axes
    np.testing.assert_allclose(_lines(ax, "running_mean")[0].get_ydata(), 0.2, atol=1e-9)
    with pytest.raises(ValueError, match="running_mean_period"):
        plots.plot_heading(r, running_mean_period=0.0)
    with pytest.raises(ValueError, match="running_mean_period"):
        plots.plot_heading(r, running_mean_period=100.0)


def test_heading_reference_step_line(run):
    fig = plots.plot_heading(run)
    assert [line.get_gid() for line in fig.axes[0].get_lines()] == ["measured"]
    refs = np.where(run.time < 2.5, 0.0, 0.2)
    (ax,) = plots.plot_heading(dataclasses.replace(run, heading_references=refs)).axes
    (reference,) = _lines(ax, "reference")
    assert reference.get_drawstyle() == "steps-post"
    np.testing.assert_array_equal(reference.get_ydata(), refs)
    # an all-NaN reference (a gait without heading) is not drawn
    nan = dataclasses.replace(run, heading_references=np.full(run.time.size, np.nan))
    assert not _lines(plots.plot_heading(nan).axes[0], "reference")


def test_cm_velocity_second_half_means(run):
    fig = plots.plot_cm_velocity(run)
    assert len(fig.axes) == 2
    half = run.time >= 2.5
    for k, ax in enumerate(fig.axes):
        (v,) = _lines(ax, "measured")
        np.testing.assert_array_equal(v.get_ydata(), run.cm_velocity[:, k])
        (mean,) = _lines(ax, "mean")
        expected = run.cm_velocity[half, k].mean()
        np.testing.assert_allclose(mean.get_ydata(), [expected, expected])
        np.testing.assert_allclose(mean.get_xdata(), [2.5, 5.0])
        assert f"{expected:.4f}" in mean.get_label()
        assert "m/s" in ax.get_ylabel()


# -- saving ---------------------------------------------------------------------------------


def test_save_figure_writes_png_atomically(run, tmp_path):
    target = tmp_path / "heading.png"
    target.write_bytes(b"old")
    out = plots.save_figure(plots.plot_heading(run), target)
    assert out == target
    data = target.read_bytes()
    assert data.startswith(PNG_MAGIC) and len(data) > 1000
    assert os.listdir(tmp_path) == ["heading.png"]  # no temporary file left behind
    # 120 dpi: the PNG's IHDR width is figure width [in] * 120
    width = int.from_bytes(data[16:20], "big")
    assert width == round(plots.plot_heading(run).get_figwidth() * plots.DPI)


def test_save_figure_missing_directory_names_path(run, tmp_path):
    target = tmp_path / "no" / "such" / "dir" / "fig.png"
    with pytest.raises(OSError, match="no/such/dir/fig.png"):
        plots.save_figure(plots.plot_cm_velocity(run), target)
    assert os.listdir(tmp_path) == []


def test_save_figure_failure_leaves_old_file_and_no_temp(run, tmp_path, monkeypatch):
    target = tmp_path / "fig.png"
    target.write_bytes(b"old")
    fig = plots.plot_heading(run)

    def broken(*args, **kwargs):
        args[0].write(b"partial")
        raise RuntimeError("disk on fire")

    monkeypatch.setattr(fig, "savefig", broken)
    with pytest.raises(RuntimeError, match="disk on fire"):
        plots.save_figure(fig, target)
    assert target.read_bytes() == b"old"
    assert os.listdir(tmp_path) == ["fig.png"]


def test_save_figure_rejects_other_formats(run, tmp_path):
    with pytest.raises(ValueError, match="fig.pdf"):
        plots.save_figure(plots.plot_heading(run), tmp_path / "fig.pdf")
    assert os.listdir(tmp_path) == []


@pytest.mark.slow
def test_standard_figures(run_with_ideal, tmp_path):
    figures = plots.standard_figures(run_with_ideal)
    standard = {"joint_angles", "torques", "trajectory", "heading", "cm_velocity"}
    assert set(figures) == standard | {"joint2_detail", "ideal_deviation"}  # it logs y_id
    assert len(figures["joint2_detail"].axes) == 2
    assert all(isinstance(fig, Figure) for fig in figures.values())
    assert len(figures["joint_angles"].axes) == N_JOINTS
    assert len(figures["cm_velocity"].axes) == 2
    for name, fig in figures.items():
        plots.save_figure(fig, tmp_path / f"{name}.png")
    assert sorted(os.listdir(tmp_path)) == sorted(f"{name}.png" for name in figures)
    assert all((tmp_path / f"{n}.png").read_bytes().startswith(PNG_MAGIC) for n in figures)


# -- robust torque axes ---------------------------------------------------------------------


def _spiky(run: Result, *, spikes: bool = True) -> Result:
    """The run with torques 0.1 sin(2 pi t) (+ joint offset) and two 5 N m heading-step spikes."""
    t = run.time
    offsets = np.linspace(-0.02, 0.02, N_JOINTS)
    torques = 0.1 * np.sin(2 * math.pi * t)[:, None] + offsets
    if spikes:
        torques[(t >= 2.0) & (t < 2.1)] = 5.0  # 10 samples, every joint
        torques[(t >= 4.0) & (t < 4.05)] = -4.0
    return dataclasses.replace(run, torques=torques)


def test_torque_axis_shows_the_steady_band_and_marks_the_spikes(run):
    r = _spiky(run)
    fig = plots.plot_torques(r)
    low, high = fig.axes[0].get_ylim()
    steady = r.torques[(r.time < 1.9) | (r.time > 4.2)]
    assert low < steady.min() and high > steady.max()  # the steady band is inside
    assert high < 5.0 and low > -4.0  # the spikes are not
    assert high - low < 3 * np.ptp(steady)  # and they no longer set the scale
    for ax in fig.axes:
        assert ax.get_ylim() == (low, high)  # shared
        up, down = _lines(ax, "clipped")  # one marker line per side
        np.testing.assert_allclose(up.get_ydata(), [high])
        np.testing.assert_allclose(up.get_xdata(), [2.0])  # first sample of the excursion
        np.testing.assert_allclose(down.get_ydata(), [low])
        (note,) = [text for text in ax.texts if text.get_gid() == "clip_note"]
        assert note.get_text() == "beyond axis: 5 / -4 N m"
    assert not fig.legends  # the markers are no series of the legend


def test_torque_axis_without_spikes_shows_everything(run):
    r = _spiky(run, spikes=False)
    fig = plots.plot_torques(r)
    low, high = fig.axes[0].get_ylim()
    assert low < r.torques.min() and high > r.torques.max()
    assert all(not _lines(ax, "clipped") and not ax.texts for ax in fig.axes)


def test_joint_detail_torque_axis_is_robust(run):
    (_top, bottom) = plots.plot_joint_detail(_spiky(run), 3).axes
    low, high = bottom.get_ylim()
    assert 0.12 < high < 5.0 and -4.0 < low < -0.12
    assert len(_lines(bottom, "clipped")) == 2


# -- running mean split at heading switches -------------------------------------------------


def _stepped(switches=(10.0, 20.0), headings=(0.0, 0.5, -0.2), period=2.0) -> Result:
    t = np.arange(0.0, 30.0 + 1e-9, 0.01)
    refs = np.full(t.size, headings[0])
    for instant, value in zip(switches, headings[1:], strict=True):
        refs[t >= instant - 1e-9] = value
    heading = refs + 0.1 * np.sin(2 * math.pi * t / period)
    return _synthetic(heading, t, heading_references=refs)


def test_heading_switches_are_the_steps_of_a_held_reference():
    r = _stepped()
    np.testing.assert_array_equal(plots.heading_switches(r, 1.0), [1000, 2000])
    # a reference that moves at every sample (LOS guidance) has no steps
    moving = dataclasses.replace(r, heading_references=0.01 * r.time)
    assert plots.heading_switches(moving, 1.0).size == 0
    assert plots.heading_switches(dataclasses.replace(r, heading_references=None), 1.0).size == 0
    # a step between stretches shorter than ``hold`` is not one
    assert plots.heading_switches(r, 10.5).size == 0


def test_running_mean_restarts_at_each_heading_switch():
    period, dt = 2.0, 0.01
    r = _stepped(period=period)
    (ax,) = plots.plot_heading(r, running_mean_period=period).axes
    segments = _lines(ax, "running_mean")
    assert len(segments) == 3
    half = (round(period / dt) - 1) * dt / 2  # a window reaches this far from its centre
    for line, (start, stop), value in zip(
        segments, [(0.0, 10.0), (10.0, 20.0), (20.0, 30.0 + dt)], (0.0, 0.5, -0.2), strict=True
    ):
        centre = line.get_xdata()
        assert centre.min() - half >= start - 1e-9 and centre.max() + half < stop - 1e-9
        # every window lies in one stretch, so it averages the sine out exactly
        np.testing.assert_allclose(line.get_ydata(), value, atol=1e-9)
    assert [t.get_text() for t in ax.get_legend().get_texts()].count("running mean (2 s)") == 1


# -- L1 figures -----------------------------------------------------------------------------


def _with_signals(run: Result, names) -> Result:
    rng = np.random.default_rng(1)
    shape = run.joint_angles.shape
    signals = {name: rng.normal(size=shape) for name in names}
    if "y_id" in signals:
        signals["y_id"] = run.joint_references + 0.01 * signals["y_id"]
    return dataclasses.replace(run, signals=signals)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("signals", "expected"),
    [
        ((), set()),
        (("u_id",), set()),
        (("y_id",), {"ideal_deviation", "joint2_detail"}),
        (("sigma_hat_m",), {"uncertainty_matched"}),
        (("sigma_hat_um", "sigma_true_um"), {"uncertainty_unmatched"}),
        (
            ("y_id", "sigma_hat_m", "sigma_hat_um", "sigma_true_m", "sigma_true_um"),
            {"ideal_deviation", "joint2_detail", "uncertainty_matched", "uncertainty_unmatched"},
        ),
    ],
)
def test_l1_figures_exist_exactly_when_their_signals_do(run, signals, expected):
    figures = plots.standard_figures(_with_signals(run, signals))
    standard = {"joint_angles", "torques", "trajectory", "heading", "cm_velocity"}
    assert set(figures) == standard | expected


@pytest.mark.slow
def test_l1_figure_of_a_signal_of_the_wrong_shape_is_left_out(run):
    r = dataclasses.replace(run, signals={"sigma_hat_m": np.zeros((run.time.size, 3))})
    assert "uncertainty_matched" not in plots.standard_figures(r)
    with pytest.raises(ValueError, match="sigma_hat_m"):
        plots.plot_uncertainty_estimates(r, "matched")
    with pytest.raises(ValueError, match="part"):
        plots.plot_uncertainty_estimates(r, "both")
    with pytest.raises(ValueError, match="y_id"):
        plots.plot_ideal_deviation(run)


def test_ideal_deviation_shows_both_errors_and_their_rms(run):
    from uwsnake.analysis.metrics import tracking_metrics

    r = _with_signals(run, ("y_id",))
    fig = plots.plot_ideal_deviation(r)
    assert len(fig.axes) == N_JOINTS
    for j, ax in enumerate(fig.axes, start=1):
        (deviation,) = _lines(ax, "measured")
        np.testing.assert_allclose(
            deviation.get_ydata(), r.joint_angles[:, j - 1] - r.signals["y_id"][:, j - 1]
        )
        (gait,) = _lines(ax, "reference")
        np.testing.assert_allclose(
            gait.get_ydata(), r.joint_angles[:, j - 1] - r.joint_references[:, j - 1]
        )
    metrics = tracking_metrics(r, r.metadata.get("transient", 2.0))
    title = fig.get_suptitle()
    assert f"{metrics['rms_y_minus_y_id']:.3g} rad" in title
    assert f"{metrics['rms_tracking_error']:.3g} rad" in title
    assert "rad" in fig.get_supylabel()


@pytest.mark.parametrize(("part", "unit"), [("matched", "N m"), ("unmatched", "rad/s")])
def test_uncertainty_estimates_against_the_truth(run, part, unit):
    suffix = "m" if part == "matched" else "um"
    r = _with_signals(run, (f"sigma_hat_{suffix}", f"sigma_true_{suffix}"))
    fig = plots.plot_uncertainty_estimates(r, part, joints=[2, 5])
    assert len(fig.axes) == 2
    for j, ax in zip((2, 5), fig.axes, strict=True):
        (estimate,) = _lines(ax, "measured")
        np.testing.assert_array_equal(
            estimate.get_ydata(), r.signals[f"sigma_hat_{suffix}"][:, j - 1]
        )
        (truth,) = _lines(ax, "overlay:true")
        np.testing.assert_array_equal(
            truth.get_ydata(), r.signals[f"sigma_true_{suffix}"][:, j - 1]
        )
    assert f"[{unit}]" in fig.get_supylabel()
    # without the truth: the estimate alone
    alone = dataclasses.replace(
        r, signals={f"sigma_hat_{suffix}": r.signals[f"sigma_hat_{suffix}"]}
    )
    assert all(
        not _lines(ax, "overlay:true") for ax in plots.plot_uncertainty_estimates(alone, part).axes
    )
