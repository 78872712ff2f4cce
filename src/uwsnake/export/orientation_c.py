"""The C code of the orientation controller's heading bias law (paper Sec. 3.2).

:class:`~uwsnake.control.orientation.OrientationL1Controller` is not linear: it measures the
heading ``varphi = mean(theta)``, wraps the heading error to ``[-pi, pi)``, generates the bias
``(nu, dnu, ddnu)`` (heading filter and nu-dynamics, or the static law eq. (10), or a user
``kappa(s)``), clips it, and turns it into the torque ``u_nu = g0 nu + g1 dnu + g2 ddnu``
that shifts the joint L1 controller's reference by ``K_g^-1 u_nu`` (eq. 11). This module
writes that law in C, statement by statement in the order of
:meth:`OrientationL1Controller.bias` and :meth:`OrientationL1Controller.update`, with the
constants the Python controller computed (its discretised filter and generator, its injection
gains); the joint L1 part is the linear step of :mod:`uwsnake.export.c_code`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from uwsnake.control.orientation import OrientationL1Controller
from uwsnake.export.tables import c_array, c_double

__all__ = ["BiasLawC", "bias_law_c"]


class BiasLawC(NamedTuple):
    """The pieces of C code of one orientation controller's bias law.

    Attributes
    ----------
    mode : str
        ``"reduced"``, ``"second_order"``, ``"static"`` or ``"kappa"`` (the Python law).
    constants : str
        ``static const double`` definitions (file scope).
    function : str
        ``static void uwsnake_bias(uwsnake_controller *c, const double *x, const double *r,
        double *torque)``, and its helpers.
    reset : str
        Statements of ``uwsnake_controller_reset`` (after the joint part).
    generator_states : int
        Size of the nu generator's state (0: none).
    description : list of str
        Lines for the header comment.
    constant_doubles : int
        Doubles in ``constants``.
    flops : int
        Floating-point operations of one call (an add, multiply, divide or compare each;
        ``fmod`` counted as one).
    """

    mode: str
    constants: str
    function: str
    reset: str
    generator_states: int
    description: list[str]
    constant_doubles: int
    flops: int


_HELPERS = """\
/* Heading varphi = e^T theta / n or its rate (docs/conventions.md), from x at offset. */
static double uwsnake_mean_links(const double *x, int offset)
{
    double sum = 0.0;
    int i;
    for (i = 0; i < UWSNAKE_N_LINKS; ++i) {
        sum += x[offset + i];
    }
    return sum / UWSNAKE_N_LINKS;
}

/* Wrap to [-pi, pi): numpy's np.mod(angle + pi, 2 pi) - pi
   (uwsnake.references.angles.wrap_angle; np.mod takes the sign of the divisor). */
static double uwsnake_wrap_angle(double angle)
{
    const double two_pi = 2.0 * uwsnake_pi;
    double m = fmod(angle + uwsnake_pi, two_pi);
    if (m != 0.0) {
        if (m < 0.0) {
            m += two_pi;
        }
    } else {
        m = 0.0;
    }
    return m - uwsnake_pi;
}

"""


def _dot(coefficients: str, vector: str, size: int) -> str:
    """C expression ``c[0] * v[0] + ... + c[size-1] * v[size-1]`` (``0.0`` when empty)."""
    terms = [f"{coefficients}[{j}] * {vector}[{j}]" for j in range(size)]
    return " + ".join(terms) if terms else "0.0"


def _matrix_rows(matrix: str, vector: str, size: int) -> list[str]:
    """C expressions of the rows of ``matrix (size x size) @ vector``."""
    return [_dot(f"{matrix}[{i}]", vector, size) for i in range(size)]


def _c_matrix(name: str, matrix: np.ndarray) -> str:
    """``static const double name[r][c]`` (a 1 x 1 zero when empty)."""
    matrix = np.atleast_2d(np.asarray(matrix, dtype=float))
    if matrix.size == 0:
        return f"static const double {name}[1][1] = {{{{0.0}}}};\n"
    rows = ", ".join("{" + ", ".join(c_double(v) for v in row) + "}" for row in matrix)
    return f"static const double {name}[{matrix.shape[0]}][{matrix.shape[1]}] = {{{rows}}};\n"


def bias_law_c(controller: OrientationL1Controller) -> BiasLawC:
    """Return the C pieces of ``controller``'s bias law (module docstring).

    The constants are the ones the Python controller uses (read from it, not recomputed), so
    that the C law does the same arithmetic on the same numbers.

    Parameters
    ----------
    controller : OrientationL1Controller
        The controller to export.

    Returns
    -------
    BiasLawC
        Its constants, C function, reset statements and sizes.
    """
    mode = controller._mode  # the law OrientationL1Controller.bias follows
    k = controller.joint.model.n - 1
    p = controller._gen_a.shape[0] if mode in ("second_order", "kappa") else 0
    constants = [
        f"static const double uwsnake_pi = {c_double(np.pi)};\n",
        c_array("uwsnake_g0", controller._g0),
        c_array("uwsnake_g1", controller._g1),
        c_array("uwsnake_g2", controller._g2),
    ]
    if mode != "kappa":
        assert controller.eta1 is not None  # the eta-law's gain, set unless mode is "kappa"
        constants += [
            f"static const double uwsnake_eta1 = {c_double(controller.eta1)};\n",
            f"static const double uwsnake_bias_gain = {c_double(controller.bias_gain)}; "
            "/* b^T beta [1/s^2] */\n",
        ]
    if mode == "reduced":
        assert controller.eta2 is not None  # likewise
        constants.append(f"static const double uwsnake_eta2 = {c_double(controller.eta2)};\n")
    if mode in ("reduced", "second_order"):
        constants.append(
            f"static const double uwsnake_filter_a = {c_double(controller._a)}; "
            "/* exp(-T / eta2) */\n"
        )
    if mode == "second_order":
        if p != 2:
            raise ValueError(f"the second-order nu generator has {p} states; expected 2")
        constants += [
            f"static const double uwsnake_mu = {c_double(controller.mu)};\n",
            f"static const double uwsnake_qv_beta = {c_double(controller.qv_beta)};\n",
        ]
    if p:
        constants += [
            _c_matrix("uwsnake_gen_ad", controller._ad),
            c_array("uwsnake_gen_bd", controller._bd[:, 0]),
        ]
    if mode == "kappa":
        c_row, b_col = controller._gen_c[0], controller._gen_b[:, 0]
        if p:
            constants += [
                _c_matrix("uwsnake_gen_a", controller._gen_a),
                c_array("uwsnake_gen_b", b_col),
                c_array("uwsnake_gen_c", c_row),
            ]
        constants += [
            f"static const double uwsnake_gen_d = {c_double(controller._gen_d)};\n",
            f"static const double uwsnake_gen_cb = {c_double(c_row @ b_col)}; /* c b */\n",
            c_array("uwsnake_qv", controller.joint.model.qv),
        ]
    if controller.nu_max is not None:
        constants.append(f"static const double uwsnake_nu_max = {c_double(controller.nu_max)};\n")

    body, flops = _law(mode, k + 1, p)
    if controller.nu_max is not None:
        body += [
            "    if (fabs(nu) > uwsnake_nu_max) { /* clipped: held bias */",
            "        nu = copysign(uwsnake_nu_max, nu);",
            "        dnu = 0.0;",
            "        ddnu = 0.0;",
            "    }",
        ]
        flops += 1
    body += [
        "    c->nu = nu;",
        "    for (i = 0; i < UWSNAKE_N_TORQUES; ++i) { /* eq. (8)/(9) or its analogue */",
        "        torque[i] = uwsnake_g0[i] * nu + uwsnake_g1[i] * dnu + uwsnake_g2[i] * ddnu;",
        "    }",
    ]
    flops += 5 * k
    function = (
        _HELPERS
        + "/* The bias (nu, dnu, ddnu) and its torque u_nu (OrientationL1Controller.bias). */\n"
        "static void uwsnake_bias(uwsnake_controller *c, const double *x, const double *r, "
        "double *torque)\n{\n" + "\n".join(body) + "\n}\n"
    )
    reset = [
        "    c->heading_filtered = uwsnake_mean_links(x0, UWSNAKE_X_LINK_ANGLES);",
        "    c->nu = 0.0;",
    ]
    reset += [f"    c->generator[{j}] = 0.0;" for j in range(p)]
    return BiasLawC(
        mode=mode,
        constants="".join(constants),
        function=function,
        reset="\n".join(reset),
        generator_states=p,
        description=_describe(controller, mode),
        constant_doubles=_constant_doubles(controller, mode, k, p),
        flops=flops,
    )


def _constant_doubles(controller: OrientationL1Controller, mode: str, k: int, p: int) -> int:
    """Doubles in the constants of :func:`bias_law_c` (for the memory count)."""
    count = 1 + 3 * k  # pi, g0, g1, g2
    count += 2 if mode != "kappa" else 0  # eta1, b^T beta
    count += 1 if mode == "reduced" else 0  # eta2
    count += 1 if mode in ("reduced", "second_order") else 0  # filter coefficient
    count += 2 if mode == "second_order" else 0  # mu, q_v^T beta
    count += p * p + p  # discretised generator
    if mode == "kappa":
        count += p * p + 2 * p + 2 + k  # a, b, c, d, c b, q_v
    return count + (1 if controller.nu_max is not None else 0)


def _law(mode: str, n: int, p: int) -> tuple[list[str], int]:
    """The statements of the bias law in ``mode`` (n links) and their operation count."""
    k = n - 1
    head = [
        "    const double varphi = uwsnake_mean_links(x, UWSNAKE_X_LINK_ANGLES); /* measured */",
        "    const double dvarphi = uwsnake_mean_links(x, UWSNAKE_X_LINK_RATES);",
        "    const double target = r[UWSNAKE_R_HEADING];",
        "    double nu, dnu, ddnu;",
        "    int i;",
    ]
    flops = 2 * (n + 1)  # the two means
    if mode == "static":
        body = [
            "    nu = -uwsnake_eta1 * uwsnake_wrap_angle(varphi - target) / uwsnake_bias_gain;"
            " /* eq. (10) */",
            "    dnu = 0.0;",
            "    ddnu = 0.0;",
            "    (void)dvarphi;",
        ]
        return head + body, flops + 9  # wrap (6), subtract, multiply, divide
    if mode == "kappa":
        z_next = _matrix_rows("uwsnake_gen_ad", "z", p)
        body = ["    double xi = 0.0, dxi = 0.0;"]
        if p:
            body += [
                "    double *z = c->generator;",
                f"    double dz[{p}], adz[{p}], z_next[{p}];",
            ]
        body += [
            "    for (i = 0; i < UWSNAKE_N_TORQUES; ++i) { /* eq. (6): q^T (phi - vartheta) */",
            "        const double phi = x[UWSNAKE_X_LINK_ANGLES + i] - "
            "x[UWSNAKE_X_LINK_ANGLES + i + 1];",
            "        const double dphi = x[UWSNAKE_X_LINK_RATES + i] - "
            "x[UWSNAKE_X_LINK_RATES + i + 1];",
            "        xi += uwsnake_qv[i] * (phi - r[UWSNAKE_R_JOINT_ANGLES + i]);",
            "        dxi += uwsnake_qv[i] * (dphi - r[UWSNAKE_R_JOINT_RATES + i]);",
            "    }",
            "    xi -= uwsnake_wrap_angle(varphi - target); /* eq. (6) */",
            "    dxi -= dvarphi;",
            f"    nu = {_dot('uwsnake_gen_c', 'z', p)} + uwsnake_gen_d * xi; /* kappa(s) xi */",
        ]
        for i, row in enumerate(_matrix_rows("uwsnake_gen_a", "z", p)):
            body.append(f"    dz[{i}] = {row} + uwsnake_gen_b[{i}] * xi;")
        body.append(f"    dnu = {_dot('uwsnake_gen_c', 'dz', p)} + uwsnake_gen_d * dxi;")
        for i, row in enumerate(_matrix_rows("uwsnake_gen_a", "dz", p)):
            body.append(f"    adz[{i}] = {row};")
        body.append(
            f"    ddnu = {_dot('uwsnake_gen_c', 'adz', p)} + uwsnake_gen_cb * dxi;"
            " /* ddxi taken as 0 */"
        )
        for i, row in enumerate(z_next):  # ZOH-exact for xi held
            body.append(f"    z_next[{i}] = {row} + uwsnake_gen_bd[{i}] * xi;")
        body += [f"    z[{i}] = z_next[{i}];" for i in range(p)]
        return head + body, flops + 8 * k + 11 + 6 * p * p + 10 * p
    filter_lines = ["    const double vh = c->heading_filtered;", "    double error;"]
    if mode == "reduced":  # the second-order law does not use the filtered rate
        filter_lines.insert(
            1,
            "    const double dvh = (varphi - vh) / uwsnake_eta2; /* eta2 dvarphi_hat = varphi - "
            "varphi_hat */",
        )
    update = [
        "    c->heading_filtered = uwsnake_filter_a * vh + (1.0 - uwsnake_filter_a) * varphi;",
        "    error = uwsnake_wrap_angle(vh - target);",
    ]
    if mode == "reduced":
        body = (
            filter_lines
            + update
            + [
                "    nu = -uwsnake_eta1 * error / uwsnake_bias_gain; /* Sec. 3.2, q^T beta = 0 */",
                "    dnu = -uwsnake_eta1 * dvh / uwsnake_bias_gain;",
                "    ddnu = -uwsnake_eta1 * (dvarphi - dvh) / (uwsnake_eta2 * uwsnake_bias_gain);",
            ]
        )
        return head + body, flops + 20
    body = (
        filter_lines
        + [
            "    double w, z0, z1;",
            "    double *z = c->generator;",
            "    (void)dvarphi;",
        ]
        + update
        + [
            "    w = uwsnake_eta1 * error;",
            "    ddnu = -uwsnake_mu * z[1] - (uwsnake_bias_gain * z[0] + w) / uwsnake_qv_beta;"
            " /* Sec. 3.2 */",
            "    nu = z[0];",
            "    dnu = z[1];",
            "    z0 = uwsnake_gen_ad[0][0] * z[0] + uwsnake_gen_ad[0][1] * z[1] + "
            "uwsnake_gen_bd[0] * w;",
            "    z1 = uwsnake_gen_ad[1][0] * z[0] + uwsnake_gen_ad[1][1] * z[1] + "
            "uwsnake_gen_bd[1] * w;",
            "    z[0] = z0;",
            "    z[1] = z1;",
        ]
    )
    return head + body, flops + 26


def _describe(controller: OrientationL1Controller, mode: str) -> list[str]:
    """Header comment lines naming the bias law and its parameters."""
    laws = {
        "reduced": "heading filter eta2 dvarphi_hat/dt = varphi - varphi_hat and the reduced "
        "nu-law nu = -eta1 wrap(varphi_hat - varphi_0) / (b^T beta) (q_v^T beta = 0)",
        "second_order": "heading filter and the nu-dynamics q^T beta (ddnu + mu dnu) + "
        "b^T beta nu = -eta1 wrap(varphi_hat - varphi_0), integrated exactly per sample",
        "static": "the static law eq. (10) nu = -eta1 wrap(varphi - varphi_0) / (b^T beta)",
        "kappa": "nu = kappa(s) xi, xi = q^T (phi - phi_ref) - wrap(varphi - varphi_0) "
        "(eq. 6), discretised exactly for xi held",
    }
    eta = "" if mode == "kappa" else f", eta1 = {controller.eta1!r} 1/s^2"
    if mode in ("reduced", "second_order"):
        eta += f", eta2 = {controller.eta2!r} s"
    clip = "none" if controller.nu_max is None else f"{controller.nu_max!r} rad"
    return [
        f"Bias law ({mode}): {laws[mode]}{eta}; b^T beta = {controller.bias_gain!r} 1/s^2.",
        f"Injection {controller.injection!r}: u_nu = g0 nu + g1 dnu + g2 ddnu, fed to the "
        "joint L1 controller as the reference shift K_g^-1 u_nu (eq. 11). Clip |nu|: "
        f"{clip}.",
    ]
