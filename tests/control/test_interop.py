"""python-control interop: the design's pieces as LTI objects, connected by signal name."""

import pathlib
import warnings

import control
import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

import uwsnake
from uwsnake import FullModel, Reference, SnakeParams
from uwsnake.control import ComputedTorqueController, Controller, JointPD
from uwsnake.control.base import linear_form_system
from uwsnake.control.joint_l1 import JointL1Controller
from uwsnake.models import StateLayout, chain_matrices
from uwsnake.models.simplified import SimplifiedModel


def test_l1_controller_as_state_space_reproduces_update():
    design = SimplifiedModel(SnakeParams.paper())
    controller = JointL1Controller(design, 0.01)
    system = controller.as_state_space()
    assert system.dt == 0.01 and system.ninputs == 24 and system.noutputs == 8
    rng = np.random.default_rng(0)
    steps = 60
    inputs = rng.normal(size=(24, steps))
    controller.l1.reset(np.zeros(16))
    expected = []
    for k in range(steps):
        x, r = inputs[:16, k], inputs[16:, k]
        expected.append(controller.l1.update(x, r) - controller.K @ x)
    response = control.forced_response(system, T=np.arange(steps) * 0.01, U=inputs)
    np.testing.assert_allclose(response.outputs, np.array(expected).T, rtol=1e-9, atol=1e-9)


def test_design_pieces_are_lti_objects():
    design = SimplifiedModel(SnakeParams.paper())
    controller = JointL1Controller(design, 0.01)
    plant = design.state_space()
    reference = controller.feedback.closed_loop()
    assert isinstance(plant, control.StateSpace) and isinstance(reference, control.StateSpace)
    # y_id = H_m K_g r has unit static gain (K_g = -(c A_m^-1 b_m)^-1, Sec. 3.1)
    np.testing.assert_allclose(control.dcgain(reference) @ controller.l1.K_g, np.eye(8), atol=1e-9)
    c1 = controller.l1.C1.as_transfer_function()
    assert abs(control.dcgain(c1) - 1.0) < 1e-12
    unmatched = controller.l1.filter_unmatched
    assert np.all(np.real(unmatched.poles()) < 0)


# -- signal names: the loop closes by name (docs/interop.md, "python-control") ---------------

ROOT = pathlib.Path(__file__).resolve().parents[2]
PAPER = SnakeParams.paper()
REFS_INVERSE = ["phi_ref", "dphi_ref", "ddphi_ref"]


def doc_snippet(name: str) -> dict:
    """Run the code block of docs/interop.md marked ``name`` with warnings as errors."""
    text = (ROOT / "docs" / "interop.md").read_text()
    marker = f"<!-- executed by tests/control/test_interop.py: {name} -->\n```python\n"
    assert marker in text, f"docs/interop.md lost the snippet {name!r}"
    code = text.split(marker, 1)[1].split("\n```", 1)[0]
    namespace: dict = {}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        exec(compile(code, f"docs/interop.md:{name}", "exec"), namespace)  # noqa: S102
    return namespace


def close_by_name(plant, controller, references):
    """``interconnect`` by signal names only, every warning an error."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return control.interconnect([plant, controller], inputs=references, outputs="phi")


def test_signal_names_match_between_plant_and_controllers():
    design = uwsnake.SimplifiedModel(PAPER)
    k = design.n_joints
    plant = design.state_space()
    assert plant.name == "snake_joints"
    assert plant.input_labels == [f"u[{i}]" for i in range(k)]
    assert plant.output_labels == [f"phi[{i}]" for i in range(k)] + [
        f"dphi[{i}]" for i in range(k)
    ]
    measured = plant.output_labels
    for controller, references in (
        (JointL1Controller(design, 0.01), ["phi_ref"]),
        (JointL1Controller(design, 0.01, reference_mode="inverse"), REFS_INVERSE),
        (JointPD(9, 0.01), ["phi_ref", "dphi_ref"]),
        (ComputedTorqueController(design, 0.01), REFS_INVERSE),
    ):
        system = controller.as_state_space()
        assert system.output_labels == plant.input_labels, type(controller)
        assert system.input_labels == measured + [
            f"{base}[{i}]" for base in references for i in range(k)
        ]
        assert system.dt == 0.01
    assert JointL1Controller(design, 0.01).as_state_space().name == "joint_l1"
    assert JointPD(9, 0.01).as_state_space(name="pd_2").name == "pd_2"
    assert uwsnake.SimplifiedModel is SimplifiedModel and "SimplifiedModel" in uwsnake.__all__


def test_documented_loops_close_without_warnings_and_are_stable():
    found = doc_snippet("closed-loop")
    for loop, controller, radius in (
        (found["l1_loop"], found["l1"], 0.9536),
        (found["pd_loop"], found["pd"], 0.9908),
    ):
        assert loop.dt == 0.01
        assert loop.nstates == 16 + controller.as_state_space().nstates
        assert loop.output_labels == [f"phi[{i}]" for i in range(8)]
        assert np.max(np.abs(loop.poles())) == pytest.approx(radius, abs=5e-4)
    # the brief's form (inplist / outlist) closes the same loop, still without a warning
    design, plant = found["design"], found["plant"]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        loop = control.interconnect(
            [plant, JointL1Controller(design, 0.01).as_state_space()],
            inplist="phi_ref",
            outlist="phi",
        )
    np.testing.assert_allclose(loop.A, found["l1_loop"].A, atol=0.0)


def test_a_name_mismatch_is_a_warning_the_documented_loop_does_not_give():
    """The check above can fail: a renamed plant output leaves the loop open, with a warning."""
    design = SimplifiedModel(PAPER)
    sampled = control.c2d(design.state_space(), 0.01)
    renamed = control.ss(sampled, outputs=[f"y[{i}]" for i in range(16)], name="renamed")
    controller = JointL1Controller(design, 0.01).as_state_space()
    with warnings.catch_warnings(), pytest.raises(UserWarning, match=r"Unused input.*phi\[0\]"):
        warnings.simplefilter("error")
        control.interconnect([renamed, controller], inputs="phi_ref", outputs="y[0:8]")


@pytest.mark.parametrize("mode", ["gait", "inverse"])
def test_l1_loop_has_unit_static_gain_from_phi_ref(mode):
    design = SimplifiedModel(PAPER)
    controller = JointL1Controller(design, 0.01, reference_mode=mode)
    references = ["phi_ref"] if mode == "gait" else REFS_INVERSE
    loop = close_by_name(
        control.c2d(design.state_space(), 0.01), controller.as_state_space(), references
    )
    assert np.max(np.abs(loop.poles())) < 1.0
    gain = control.dcgain(loop)
    assert gain.shape == (8, 8 * len(references))
    np.testing.assert_allclose(gain[:, :8], np.eye(8), atol=1e-10)
    # at the gait frequency: "gait" keeps the lag of H_m K_g (0.926, -34.4 deg), "inverse"
    # undoes it up to the sample and hold (0.993, -0.4 deg); phi_ref = e^{jwt} enters as
    # (1, jw, (jw)^2) phi_ref in "inverse" mode
    omega = np.pi
    response = loop(np.exp(1j * omega * 0.01))
    if mode == "inverse":
        response = sum((1j * omega) ** p * response[:, 8 * p : 8 * p + 8] for p in range(3))
    diagonal = np.diag(response)
    magnitude, phase = np.abs(diagonal), np.degrees(np.angle(diagonal))
    expected = {"gait": (0.926, -34.4), "inverse": (0.993, -0.41)}[mode]
    np.testing.assert_allclose(magnitude, expected[0], atol=2e-3)
    np.testing.assert_allclose(phase, expected[1], atol=0.1)


def test_l1_inverse_mode_state_space_reproduces_update():
    """The folded reference map of ``"inverse"`` mode is the one ``update`` applies."""
    design = SimplifiedModel(PAPER)
    controller = JointL1Controller(design, 0.01, reference_mode="inverse")
    system = controller.as_state_space()
    rng = np.random.default_rng(1)
    steps = 40
    inputs = rng.normal(size=(40, steps))  # phi, dphi, phi_ref, dphi_ref, ddphi_ref
    layout = FullModel(PAPER).layout
    x0 = np.zeros(layout.size)
    expected = []
    for k in range(steps):
        x = np.zeros(layout.size)
        x[layout.link_angles] = chain_matrices(9).T @ inputs[:8, k]
        x[layout.link_rates] = chain_matrices(9).T @ inputs[8:16, k]
        reference = Reference(inputs[16:24, k], inputs[24:32, k], inputs[32:, k], 0.0)
        if k == 0:
            controller.reset(0.0, x0, reference)
        expected.append(controller.update(0.01 * k, x, reference))
    response = control.forced_response(system, T=np.arange(steps) * 0.01, U=inputs)
    np.testing.assert_allclose(response.outputs, np.array(expected).T, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("proportional_gain", [1.5, 10.0])
def test_pd_loop_static_gain_is_the_stiffness_formula(proportional_gain):
    """phi = k_p (k_p I + J1 M_v1)^-1 phi_ref at rest: not I while swimming, I at v_ref = 0."""
    kp = proportional_gain
    for v_ref in (0.2, 0.0):
        design = SimplifiedModel(PAPER, v_ref=v_ref)
        pd = JointPD(9, 0.01, proportional_gain=kp)
        loop = close_by_name(
            control.c2d(design.state_space(), 0.01), pd.as_state_space(), ["phi_ref", "dphi_ref"]
        )
        assert np.max(np.abs(loop.poles())) < 1.0
        gain = control.dcgain(loop)[:, :8]
        formula = kp * np.linalg.inv(kp * np.eye(8) + design.J1 @ design.Mv1)
        np.testing.assert_allclose(gain, formula, atol=1e-10)
        off_identity = np.abs(gain - np.eye(8)).max()
        if v_ref == 0.0:
            assert off_identity < 1e-10
        elif kp == 1.5:  # the documented numbers
            assert off_identity == pytest.approx(0.1945, abs=1e-3)
            assert np.diag(gain).min() == pytest.approx(0.881, abs=1e-3)
            assert np.diag(gain).max() == pytest.approx(1.086, abs=1e-3)
        else:
            assert 1e-3 < off_identity < 0.1945


def test_as_state_space_of_a_controller_without_linear_form_is_an_error():
    class Bang(Controller):
        sample_time = 0.01

        def reset(self, t0, x0, reference):
            pass

        def update(self, t, x, reference):
            return np.sign(reference.joint_angles)

    with pytest.raises(ValueError, match="Bang is not linear time-invariant"):
        Bang().as_state_space()


# -- the full model as a python-control nonlinear system ---------------------------------------


def joint_maps(n):
    """``S`` (x -> [phi; dphi]) and ``R`` ([phi; dphi] -> x, theta = T phi) for n links."""
    layout, chain = StateLayout(n), chain_matrices(n)
    select = np.zeros((2 * n - 2, layout.size))
    select[: n - 1, layout.link_angles] = chain.D
    select[n - 1 :, layout.link_rates] = chain.D
    embed = np.zeros((layout.size, 2 * n - 2))
    embed[layout.link_angles, : n - 1] = chain.T
    embed[layout.link_rates, n - 1 :] = chain.T
    return select, embed


def test_full_model_nlsys_linearisation_against_simplified_model():
    found = doc_snippet("nonlinear")
    snake, linear, full = found["snake"], found["linear"], found["full"]
    n, k = 9, 8
    assert isinstance(snake, control.NonlinearIOSystem) and snake.nstates == 2 * n + 4
    assert linear.state_labels[: n + 1] == [f"theta[{i}]" for i in range(n)] + ["p[0]"]
    # the nlsys is FullModel.rhs itself
    x = found["swimming"] + 0.01 * np.random.default_rng(2).normal(size=2 * n + 4)
    u = np.linspace(-0.5, 0.5, k)
    np.testing.assert_array_equal(snake.dynamics(0.0, x, u), full.rhs(0.0, x, u))
    select, embed = joint_maps(n)
    np.testing.assert_array_equal(linear.C, select)
    np.testing.assert_array_equal(linear.D, 0.0)
    design = SimplifiedModel(PAPER, v_ref=0.2)
    a, b = np.asarray(linear.A), np.asarray(linear.B)
    # input gain: exact
    np.testing.assert_allclose(select @ b, design.b, rtol=1e-9, atol=1e-9 * np.abs(design.b).max())
    # the documented relation: damping c_n/(m + mu_n), stiffness rho M_v1
    ddp = full.accelerations(found["swimming"], np.zeros(k))[1]
    v = 0.2
    rho = (v * (PAPER.c_n - PAPER.c_t - PAPER.c_t2 * v) + PAPER.mu_n * ddp[0]) / (
        v * (PAPER.c_n - PAPER.c_t)
    )
    mu_full = PAPER.c_n / (PAPER.mass + PAPER.mu_n)
    assert rho == pytest.approx(0.974, abs=5e-4) and ddp[0] == pytest.approx(-0.0707, abs=1e-4)
    assert mu_full == pytest.approx(7.199, abs=1e-3) and design.mu == pytest.approx(
        7.369, abs=1e-3
    )
    joint_block = select @ a @ embed
    relation = np.block([[np.zeros((k, k)), np.eye(k)], [-rho * design.Mv1, -mu_full * np.eye(k)]])
    scale = max(np.abs(design.Mv1).max(), mu_full)
    np.testing.assert_allclose(joint_block, relation, atol=1e-5 * scale)
    # ... which is not the simplified model: the two gaps are real
    assert np.abs(joint_block - design.A_p).max() > 0.1
    # the joints are not driven by heading, position or CM velocity
    layout = StateLayout(n)
    others = np.zeros((layout.size, 6))
    others[layout.link_angles, 0] = 1.0  # heading
    others[layout.link_rates, 1] = 1.0  # heading rate
    others[layout.position, 2:4] = np.eye(2)
    others[layout.velocity, 4:6] = np.eye(2)
    assert np.abs(select @ a @ others).max() < 1e-5
    # eigenvalues of the joint block within 3 % (measured 2.3 %) of A_p's
    full_eig, simple_eig = np.linalg.eigvals(joint_block), np.linalg.eigvals(design.A_p)
    rows, cols = linear_sum_assignment(np.abs(full_eig[:, None] - simple_eig[None, :]))
    gap = np.abs(full_eig[rows] - simple_eig[cols]) / np.abs(simple_eig[cols])
    assert 0.01 < gap.max() < 0.03
    assert full_eig.real.max() == pytest.approx(0.567, abs=1e-3)
    assert full_eig.real.max() == pytest.approx(simple_eig.real.max(), rel=0.01)


def test_full_model_nlsys_at_rest_matches_the_simplified_model_at_v_ref_zero():
    found = doc_snippet("nonlinear")
    rest, at_rest = found["rest"], found["at_rest"]
    layout = StateLayout(9)
    np.testing.assert_allclose(rest[layout.rates], 0.0, atol=1e-12)
    np.testing.assert_allclose(found["u_rest"], 0.0, atol=1e-12)
    select, embed = joint_maps(9)
    joint_block = select @ np.asarray(at_rest.A) @ embed
    design = SimplifiedModel(PAPER, v_ref=0.0)
    mu_full = PAPER.c_n / (PAPER.mass + PAPER.mu_n)
    expected = design.A_p.copy()
    expected[8:, 8:] *= mu_full / design.mu  # the damping gap only; no stiffness at rest
    np.testing.assert_allclose(joint_block, expected, atol=1e-5 * mu_full)
    np.testing.assert_allclose(design.Mv1, 0.0, atol=0.0)


def test_linear_form_system_names_and_checks():
    pd = JointPD(4, 0.01)
    form = pd.linear_form()
    generic = linear_form_system(form, 0.01)  # no names given: the reference vector is w
    assert generic.input_labels[6:] == [f"w[{i}]" for i in range(6)]
    assert generic.name.startswith("sys[")
    np.testing.assert_array_equal(generic.D, pd.as_state_space().D)
    with pytest.raises(ValueError, match=r"name 1 x 3 inputs; the reference has 6"):
        linear_form_system(form, 0.01, reference_signals=("phi_ref",))
    with pytest.raises(ValueError, match=r"reference_map has shape \(3, 3\); expected \(6, any\)"):
        linear_form_system(form, 0.01, reference_map=np.eye(3))
    # a map folds named references into w: w = [phi_ref; 0] keeps only the k_p part
    fold = np.vstack([np.eye(3), np.zeros((3, 3))])
    folded = linear_form_system(form, 0.01, reference_signals=("phi_ref",), reference_map=fold)
    np.testing.assert_array_equal(folded.D[:, 6:], pd.proportional_gain * np.eye(3))
