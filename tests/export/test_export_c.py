"""``uwsnake export-c``: the generated C controller against the Python controller.

Each case records a closed-loop run of the Python controller (Python executor, 5 s), feeds
the measured states and references the controller saw to the compiled C code (reset, then
one step per sample) and compares the torques: absolute agreement within 1e-9 N m.
"""

from __future__ import annotations

import dataclasses
import math
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from uwsnake.cli import main
from uwsnake.control.actuator_model import ActuatorModel
from uwsnake.control.base import Controller, LinearForm
from uwsnake.control.l1_margins import redesign
from uwsnake.control.orientation import OrientationL1Controller
from uwsnake.experiments import load_scenario, setup_run
from uwsnake.export import (
    HEADER_NAME,
    SOURCE_NAME,
    c_controller_sources,
    exportable,
    write_c_controller,
)
from uwsnake.references.angles import wrap_angle
from uwsnake.sim import run_simulation

COMPILER = shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
needs_compiler = pytest.mark.skipif(COMPILER is None, reason="no C compiler (cc/gcc/clang)")
FLAGS = ["-std=c99", "-Wall", "-Wextra", "-pedantic", "-Werror", "-O2"]
#: Absolute tolerance on the torques [N m] (the runs' torques are up to ~1 N m).
TOLERANCE = 1e-9
DURATION = 5.0

DRIVER = r"""
#include <stdio.h>
#include <stdlib.h>
#include "uwsnake_controller.h"

/* driver IN OUT N: IN holds x0 (UWSNAKE_STATE_SIZE doubles), then N rows
   [t, x (UWSNAKE_STATE_SIZE), r (UWSNAKE_REFERENCE_SIZE)]; OUT gets N rows of u. */
int main(int argc, char **argv)
{
    static uwsnake_controller c;
    double x0[UWSNAKE_STATE_SIZE];
    double row[1 + UWSNAKE_STATE_SIZE + UWSNAKE_REFERENCE_SIZE];
    double u[UWSNAKE_N_TORQUES];
    const size_t width = sizeof row / sizeof row[0];
    FILE *in, *out;
    long n, k;
    printf("%.17g %d %d %d %d %lu\n", UWSNAKE_SAMPLE_TIME, UWSNAKE_N_LINKS, UWSNAKE_STATE_SIZE,
           UWSNAKE_REFERENCE_SIZE, UWSNAKE_N_TORQUES, (unsigned long)sizeof(uwsnake_controller));
    if (argc != 4) {
        return 2;
    }
    in = fopen(argv[1], "rb");
    out = fopen(argv[2], "wb");
    n = strtol(argv[3], NULL, 10);
    if (in == NULL || out == NULL) {
        return 3;
    }
    if (fread(x0, sizeof(double), UWSNAKE_STATE_SIZE, in) != UWSNAKE_STATE_SIZE) {
        return 4;
    }
    uwsnake_controller_reset(&c, x0);
    for (k = 0; k < n; ++k) {
        if (fread(row, sizeof(double), width, in) != width) {
            return 5;
        }
        uwsnake_controller_step(&c, row[0], row + 1, row + 1 + UWSNAKE_STATE_SIZE, u);
        if (fwrite(u, sizeof(double), UWSNAKE_N_TORQUES, out) != UWSNAKE_N_TORQUES) {
            return 6;
        }
    }
    fclose(in);
    return fclose(out) == 0 ? 0 : 7;
}
"""


class Recorder(Controller):
    """Runs ``inner`` and records what it was given and what it returned."""

    def __init__(self, inner: Controller, n_links: int) -> None:
        self.inner, self.n_links, self.sample_time = inner, n_links, inner.sample_time
        self.rows, self.torques, self.nu = [], [], []

    def reset(self, t0, x0, reference):
        self.x0 = np.array(x0, dtype=float)
        self.rows, self.torques, self.nu = [], [], []
        self.inner.reset(t0, x0, reference)

    def update(self, t, x, reference):
        u = np.array(self.inner.update(t, x, reference), dtype=float)
        r = [reference.joint_angles, reference.joint_rates, reference.joint_accelerations]
        if isinstance(self.inner, OrientationL1Controller):
            r.append([reference.heading])
            self.nu.append(float(self.inner.signals()["nu"][0]))
        self.rows.append(np.concatenate([[t], x, *r]))
        self.torques.append(u)
        return u


def _compile(directory: Path, driver: str = DRIVER) -> Path:
    (directory / "driver.c").write_text(driver)
    program = directory / "driver"
    command = [COMPILER, *FLAGS, "-o", str(program), "driver.c", SOURCE_NAME, "-lm"]
    done = subprocess.run(command, cwd=directory, capture_output=True, text=True)
    assert done.returncode == 0 and not done.stderr, done.stderr  # -Werror: no warnings
    return program


def _record(setup, controller: Controller) -> Recorder:
    recorder = Recorder(controller, setup.model.n_links)
    run_simulation(dataclasses.replace(setup.simulation, controller=recorder), compiled=False)
    return recorder


def _replay(controller: Controller, recorder: Recorder, directory: Path) -> np.ndarray:
    """Export ``controller``, compile it, replay the recorded run; return the C torques."""
    n = recorder.n_links
    header, source = write_c_controller(controller, directory, n_links=n, title="test")
    assert (header.name, source.name) == (HEADER_NAME, SOURCE_NAME)
    program = _compile(directory)
    rows = np.array(recorder.rows)
    np.concatenate([recorder.x0, rows.ravel()]).astype("<f8").tofile(directory / "in.bin")
    done = subprocess.run(
        [str(program), "in.bin", "out.bin", str(len(rows))],
        cwd=directory,
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.returncode
    sample_time, links, size, r_size, joints, struct_bytes = done.stdout.split()
    summary = c_controller_sources(controller, n_links=n).summary
    assert int(struct_bytes) == summary.struct_bytes  # the RAM the docs report
    assert float(sample_time) == controller.sample_time  # the macro round-trips
    assert (int(links), int(size), int(joints)) == (n, 2 * n + 4, n - 1)
    assert int(r_size) == rows.shape[1] - 1 - (2 * n + 4)
    return np.fromfile(directory / "out.bin", dtype="<f8").reshape(len(rows), n - 1)


def _check(controller, setup, directory: Path) -> tuple[float, float, Recorder]:
    recorder = _record(setup, controller)
    expected = np.array(recorder.torques)
    got = _replay(controller, recorder, directory)
    error = float(np.max(np.abs(got - expected)))
    assert error <= TOLERANCE, f"max |u_C - u_Python| = {error:.3g} N m"
    print(f"max |u_C - u_Python| = {error:.3g} N m, max |u| = {np.max(np.abs(expected)):.3g} N m")
    return error, float(np.max(np.abs(expected))), recorder


def _setup(name: str, overrides: dict | None = None):
    return setup_run(
        load_scenario(name).with_overrides({"duration": DURATION, **(overrides or {})})
    )


@needs_compiler
@pytest.mark.parametrize(
    ("name", "overrides", "reads"),
    [
        ("pd-lateral-undulation", {}, "phi_ref, dphi_ref;"),
        ("paper-case1", {}, "phi_ref;"),  # L1 on the gait: only the angles
        ("paper-case1", {"l1.reference": "inverse"}, "phi_ref, dphi_ref, ddphi_ref;"),
        ("paper-case1", {"controller": "computed_torque"}, "phi_ref, dphi_ref, ddphi_ref;"),
    ],
)
def test_linear_controllers_match_python(tmp_path, name, overrides, reads):
    setup = _setup(name, overrides)
    error, scale, recorder = _check(setup.controller, setup, tmp_path)
    assert len(recorder.rows) >= round(DURATION / setup.controller.sample_time)
    assert scale > 0.05  # the run exercises the controller
    header = (tmp_path / HEADER_NAME).read_text()
    comment = " ".join(line.lstrip(" *") for line in header.split("*/")[0].splitlines())
    assert f"This controller reads {reads}" in " ".join(comment.split())


ORIENTATION = {"orientation.schedule_times": [1.0, 3.0]}  # 0 -> pi/6 -> 0 rad within 5 s


@needs_compiler
@pytest.mark.parametrize(
    ("overrides", "mode"),
    [
        ({}, "reduced"),
        ({"orientation.injection": "paper"}, "reduced"),
        ({"orientation.bias_form": "static"}, "static"),
        ({"orientation.beta": (1.0 + 0.3 * np.linspace(-1.0, 1.0, 8)).tolist()}, "second_order"),
        ({"orientation.nu_max": 0.05}, "reduced"),
    ],
)
def test_orientation_controller_matches_python_across_heading_steps(tmp_path, overrides, mode):
    setup = _setup("paper-orientation", {**ORIENTATION, **overrides})
    controller = setup.controller
    assert controller._mode == mode
    error, scale, recorder = _check(controller, setup, tmp_path)
    headings = np.array(recorder.rows)[:, -1]
    assert set(np.round(headings, 12)) == {0.0, round(math.pi / 6, 12)}  # both steps inside
    nu = np.abs(recorder.nu)
    assert nu.max() > 0.04  # the bias law acts
    if "orientation.nu_max" in overrides:
        assert np.count_nonzero(nu == 0.05) > 10  # the clip acts
    source = (tmp_path / SOURCE_NAME).read_text()
    assert ("uwsnake_nu_max" in source) == ("orientation.nu_max" in overrides)


@needs_compiler
@pytest.mark.parametrize(("name", "n_links"), [("paper-orientation", 5), ("paper-case1", 4)])
def test_other_robot_sizes_match_python(tmp_path, name, n_links):
    setup = _setup(
        name, {**(ORIENTATION if "orientation" in name else {}), "robot.n_links": n_links}
    )
    assert setup.model.n_links == n_links
    _check(setup.controller, setup, tmp_path)


@needs_compiler
@pytest.mark.parametrize("kappa", [((-0.6,), (1.0, 3.0, 2.0)), ((-0.3, -0.6), (1.0, 2.0))])
def test_orientation_kappa_law_matches_python(tmp_path, kappa):
    setup = _setup("paper-orientation", ORIENTATION)
    controller = OrientationL1Controller(setup.controller.joint, kappa=kappa)
    _, _, recorder = _check(controller, setup, tmp_path)
    assert np.max(np.abs(recorder.nu)) > 0.01


@needs_compiler
def test_c_wrap_angle_is_numpy_wrap_angle(tmp_path):
    setup = _setup("paper-orientation")
    write_c_controller(setup.controller, tmp_path, n_links=9)
    driver = r"""
#include <stdio.h>
#include "uwsnake_controller.c"
int main(void)
{
    double a;
    while (fread(&a, sizeof a, 1, stdin) == 1) {
        const double w = uwsnake_wrap_angle(a);
        fwrite(&w, sizeof w, 1, stdout);
    }
    return 0;
}
"""
    (tmp_path / "wrap.c").write_text(driver)
    done = subprocess.run(
        [COMPILER, "-std=c99", "-Wall", "-Wextra", "-pedantic", "-o", "wrap", "wrap.c", "-lm"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    pi = math.pi
    edges = [0.0, -0.0, pi, -pi, 2 * pi, -2 * pi, 3 * pi, -3 * pi, 1e-300, -1e-300, 1e6]
    edges += [np.nextafter(v, s) for v in (pi, -pi) for s in (0.0, 10.0)]
    angles = np.concatenate([edges, np.random.default_rng(1).uniform(-40.0, 40.0, 2000)])
    out = subprocess.run(
        [str(tmp_path / "wrap")], input=angles.astype("<f8").tobytes(), capture_output=True
    ).stdout
    got = np.frombuffer(out, dtype="<f8")
    expected = np.array([wrap_angle(a) for a in angles])
    np.testing.assert_array_equal(got, expected)  # bit for bit
    assert got.min() >= -pi and got.max() < pi


def test_tables_are_full_precision_and_skip_zeros():
    setup = _setup("pd-lateral-undulation")
    sources = c_controller_sources(setup.controller, n_links=9)
    values = re.search(r"uwsnake_step_values\[(\d+)\] = \{([^}]*)\}", sources.source)
    numbers = [float(v) for v in values.group(2).split(",")]
    kp, kd = setup.controller.proportional_gain, setup.controller.derivative_gain
    # u_i = -kp phi_i - kd dphi_i + kp phi_ref,i + kd dphi_ref,i: 4 entries per row, no zeros
    assert int(values.group(1)) == 32 == sources.summary.step_nonzeros
    assert numbers == [-kp, -kd, kp, kd] * 8
    assert "#define UWSNAKE_SAMPLE_TIME 0.01 " in sources.header
    assert "void uwsnake_controller_step(uwsnake_controller *c, double t, const double *x," in (
        sources.header
    )


def test_step_matrix_reproduces_the_linear_form():
    from uwsnake.export.tables import step_matrix

    controller = _setup("paper-case1").controller
    form = controller.linear_form()
    k = 8
    m = step_matrix(form, k)
    rng = np.random.default_rng(2)
    z, y, rho = (
        rng.standard_normal(form.A.shape[0]),
        rng.standard_normal(2 * k),
        rng.standard_normal(3 * k),
    )
    w = rho[:k]  # reference "gait": w = phi_ref
    out = m @ np.concatenate([z, y, rho])
    v = np.concatenate([y, w])
    np.testing.assert_allclose(out[:k], form.C[:k] @ z + form.D[:k] @ v, rtol=0, atol=1e-12)
    np.testing.assert_allclose(out[k:], form.A @ z + form.B @ v, rtol=0, atol=1e-12)


class _NonlinearReference(Controller):
    sample_time = 0.01
    n_links = 3

    def reset(self, t0, x0, reference):
        pass

    def update(self, t, x, reference):
        return np.zeros(2)

    def linear_form(self):
        return LinearForm(
            np.zeros((0, 0)),
            np.zeros((0, 6)),
            np.zeros((2, 0)),
            np.zeros((2, 6)),
            lambda ref: np.sin(ref.joint_angles),
            {},
            lambda y0: np.zeros(0),
        )


def test_bad_controllers_are_clear_errors():
    mrac = _setup("paper-case1", {"controller": "mrac"}).controller
    assert not exportable(mrac)
    with pytest.raises(ValueError, match=r"ModelReferenceAdaptiveController has no C export.*"):
        c_controller_sources(mrac, n_links=9)
    with pytest.raises(ValueError, match="n_links=9; n_links=5 was given"):
        c_controller_sources(_setup("paper-case1").controller, n_links=5)
    with pytest.raises(ValueError, match="reference_vector is not linear"):
        c_controller_sources(_NonlinearReference(), n_links=3)
    # an orientation controller is exportable by class, but not over a limiting joint controller
    joint = _setup("paper-orientation", ORIENTATION).controller.joint
    limited = redesign(joint, actuators=ActuatorModel(8, joint.sample_time, torque_limit=1.0))
    with pytest.raises(ValueError, match="limits or delays the torque.*valid: actuators=None"):
        c_controller_sources(OrientationL1Controller(limited), n_links=9)


def test_cli_writes_the_files(tmp_path, capsys):
    out = tmp_path / "firmware"
    assert main(["export-c", "paper-case1", "--out", str(out), "--set", "sample_time=0.005"]) == 0
    header = (out / HEADER_NAME).read_text()
    assert "#define UWSNAKE_SAMPLE_TIME 0.005 " in header
    assert "scenario 'paper-case1'" in header
    expected = c_controller_sources(
        _setup("paper-case1", {"sample_time": 0.005}).controller, n_links=9, title=""
    )
    assert (out / SOURCE_NAME).read_text() == expected.source
    assert "l1 (JointL1Controller)" in capsys.readouterr().out


def test_cli_refuses_a_nonlinear_controller(tmp_path, capsys):
    status = main(["export-c", "paper-case1", "--set", "controller=mrac", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert status == 2 and err.count("\n") == 1 and "Traceback" not in err
    assert "controller 'mrac'" in err and "ModelReferenceAdaptiveController" in err
    assert re.search(r"exportable controllers: .*\bpd\b.*\bl1\b.*\borientation_l1\b", err), err
    assert not (tmp_path / HEADER_NAME).exists()


def test_cli_unwritable_out_is_exit_2(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    status = main(["export-c", "pd-lateral-undulation", "--out", str(blocker / "sub")])
    err = capsys.readouterr().err
    assert status == 2 and err.count("\n") == 1 and str(blocker / "sub") in err


def test_write_c_controller_unwritable_directory_names_it(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    controller = _setup("pd-lateral-undulation").controller
    with pytest.raises(ValueError, match="cannot be written") as info:
        write_c_controller(controller, blocker / "sub", n_links=9)
    assert str(blocker / "sub") in str(info.value)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]  # nothing left behind
