"""The text of a generated C controller: header, source, and their sizes and costs.

:class:`ControllerText` lays out the two files of :func:`uwsnake.export.c_controller_sources`
from the parts the generator computed: the step and reset matrices in compressed rows
(:mod:`uwsnake.export.tables`) and, for the orientation controller, the bias law
(:mod:`uwsnake.export.orientation_c`).
"""

from __future__ import annotations

import textwrap
from typing import NamedTuple

from uwsnake.export.orientation_c import BiasLawC
from uwsnake.export.tables import SparseTable, c_double
from uwsnake.models.layout import StateLayout

__all__ = ["HEADER_NAME", "SOURCE_NAME", "ControllerText", "ExportSummary"]

HEADER_NAME = "uwsnake_controller.h"
SOURCE_NAME = "uwsnake_controller.c"


class ExportSummary(NamedTuple):
    """Sizes and costs of one generated controller.

    Attributes
    ----------
    controller : str
        Class name of the exported controller.
    kind : str
        ``"linear"`` or ``"orientation_l1/<bias law>"``.
    n_links, reference_size, controller_states : int
        Links n, length of ``r``, internal states (linear part plus bias generator and
        heading filter).
    step_shape : tuple of int
        Dense shape of the step matrix (rows ``[u; z+]``, columns of its input vector).
    step_nonzeros : int
        Stored (non-zero) entries of the step matrix.
    flops_per_step : int
        Floating-point operations of one ``uwsnake_controller_step`` (each add, multiply,
        divide, compare; a multiply-add is 2).
    table_bytes : int
        Constant tables (flash): step and reset matrices with their indices, bias constants.
    struct_bytes : int
        ``sizeof(uwsnake_controller)`` (RAM): doubles only.
    """

    controller: str
    kind: str
    n_links: int
    reference_size: int
    controller_states: int
    step_shape: tuple[int, int]
    step_nonzeros: int
    flops_per_step: int
    table_bytes: int
    struct_bytes: int


_R_BLOCKS = (
    ("UWSNAKE_R_JOINT_ANGLES", "phi_ref", "gait joint angles [rad]"),
    ("UWSNAKE_R_JOINT_RATES", "dphi_ref", "their rates [rad/s]"),
    ("UWSNAKE_R_JOINT_ACCELERATIONS", "ddphi_ref", "their accelerations [rad/s^2]"),
)


class ControllerText:
    """The header and source of one export.

    Parameters
    ----------
    controller : Controller
        The exported controller (its class name and ``sample_time`` go into the files).
    layout : StateLayout
        The robot's state layout.
    q : int
        States of the linear part.
    step, reset : SparseTable
        The step matrix ``[u; z+] = M [z; phi; dphi; r_joint (; u_nu)]`` and ``Z0``.
    index : str
        C type of the table indices.
    bias : BiasLawC or None
        The orientation controller's bias law.
    title : str
        A line for the header comment.
    """

    def __init__(
        self,
        controller,
        layout: StateLayout,
        *,
        q: int,
        step: SparseTable,
        reset: SparseTable,
        index: str,
        bias: BiasLawC | None,
        title: str,
    ) -> None:
        self.controller, self.layout, self.q = controller, layout, q
        self.step, self.reset, self.index = step, reset, index
        self.bias, self.title = bias, title
        self.k = layout.n_joints
        self.r_size = 3 * self.k + (1 if bias is not None else 0)
        self.inputs = step.shape[1]
        self.p = bias.generator_states if bias is not None else 0

    # ------------------------------------------------------------------ sizes and costs
    def _struct_doubles(self) -> int:
        doubles = max(self.q, 1) + self.inputs
        if self.bias is not None:
            doubles += 2 + self.p
        return doubles

    def summary(self) -> ExportSummary:
        """The :class:`ExportSummary` of this export.

        Returns
        -------
        ExportSummary
            Sizes, non-zeros, flops per step and bytes of tables and state.
        """
        flops = 2 * self.step.nonzeros + 2 * self.k
        tables = self.step.table_bytes(index=self.index) + self.reset.table_bytes(index=self.index)
        kind = "linear"
        states = self.q
        if self.bias is not None:
            flops += self.bias.flops
            kind = f"orientation_l1/{self.bias.mode}"
            states += self.p + (1 if self.bias.mode in ("reduced", "second_order") else 0)
            tables += 8 * self.bias.constant_doubles
        return ExportSummary(
            controller=type(self.controller).__name__,
            kind=kind,
            n_links=self.layout.n_links,
            reference_size=self.r_size,
            controller_states=states,
            step_shape=self.step.shape,
            step_nonzeros=self.step.nonzeros,
            flops_per_step=flops,
            table_bytes=tables,
            struct_bytes=8 * self._struct_doubles(),
        )

    # ------------------------------------------------------------------------- header
    def _used_reference(self) -> str:
        """Which entries of r change u (non-zero columns of the step matrix)."""
        used_columns = set(self.step.columns.tolist())
        first = self.q + 2 * self.k
        kappa = self.bias is not None and self.bias.mode == "kappa"  # xi reads phi_ref, dphi_ref
        used = [
            symbol
            for b, (_, symbol, _) in enumerate(_R_BLOCKS)
            if used_columns & set(range(first + b * self.k, first + (b + 1) * self.k))
            or (kappa and b < 2)
        ]
        if self.bias is not None:
            used.append("varphi_0")
        return ", ".join(used) if used else "none"

    def header(self) -> str:
        """The text of the header file.

        Returns
        -------
        str
            The C99 header: layout macros, the state struct and the function prototypes.
        """
        layout, k, n = self.layout, self.k, self.layout.n_links
        summary = self.summary()
        name = type(self.controller).__name__
        lines = [
            f"/* {HEADER_NAME}: {name} as C99, generated by uwsnake export-c. Do not edit.",
        ]
        if self.title:
            lines.append(f" * {self.title}")
        lines += [
            " *",
            " * Call uwsnake_controller_reset once with the first measured state, then",
            " * uwsnake_controller_step every UWSNAKE_SAMPLE_TIME seconds; hold u until the next",
            " * step. Torques are not saturated here: saturate them on the robot side.",
            " *",
            f" * x: UWSNAKE_STATE_SIZE = {layout.size} doubles, the measured full state "
            "(docs/conventions.md):",
            " *   x[UWSNAKE_X_LINK_ANGLES + j]  theta_{j+1}, absolute angle of link j+1 to the "
            "x axis [rad]",
            " *                                 (link 1 is the tail, link n the head)",
            " *   x[UWSNAKE_X_POSITION + 0..1]  centre of mass p [m] (not used)",
            " *   x[UWSNAKE_X_LINK_RATES + j]   dtheta_{j+1} [rad/s]",
            " *   x[UWSNAKE_X_VELOCITY + 0..1]  dp [m/s] (not used)",
            f" * r: UWSNAKE_REFERENCE_SIZE = {self.r_size} doubles, the reference of this sample "
            "(uwsnake Reference):",
        ]
        for macro, symbol, text in _R_BLOCKS:
            lines.append(f" *   {f'r[{macro} + i]':38s} {symbol}_(i+1), {text}")
        if self.bias is not None:
            lines.append(
                f" *   {'r[UWSNAKE_R_HEADING]':38s} varphi_0, desired heading (mean(theta)) [rad]"
            )
        lines += _comment(
            f"Index i = 0..{k - 1} is joint i+1, between links i+1 and i+2. This controller "
            f"reads {self._used_reference()}; the other entries do not change u.",
            indent="  ",
        )
        lines += _comment(
            "u: UWSNAKE_N_TORQUES doubles, joint torques [N m]; u[i] acts +u[i] on link i+1 "
            "and -u[i] on link i+2."
        )
        lines += [" * t: the sample's time [s]; unused (the controller is time-invariant).", " *"]
        lines += _comment(f"Controller: {self._describe()}")
        for line in self.bias.description if self.bias is not None else ():
            lines += _comment(line)
        if self.bias is not None:
            used = "fmod" if self.controller.nu_max is None else "fmod, fabs and copysign"
            lines += _comment(f"Uses {used} of <math.h>: link with -lm.")
        lines += _comment(
            f"Cost per step: {summary.flops_per_step} floating-point operations; constant "
            f"tables {summary.table_bytes} bytes; sizeof(uwsnake_controller) = "
            f"{summary.struct_bytes} bytes."
        )
        lines.append(" */")
        macros = {
            "UWSNAKE_SAMPLE_TIME": (c_double(self.controller.sample_time), "sample time T [s]"),
            "UWSNAKE_N_LINKS": (n, "links n"),
            "UWSNAKE_N_TORQUES": (k, "joints n - 1: torques"),
            "UWSNAKE_STATE_SIZE": (layout.size, "length of x: 2n + 4"),
            "UWSNAKE_REFERENCE_SIZE": (self.r_size, "length of r"),
            "UWSNAKE_CONTROLLER_STATES": (self.q, "states of the linear part"),
            "UWSNAKE_WORK_SIZE": (self.inputs, "input vector of the step matrix"),
            "UWSNAKE_X_LINK_ANGLES": (layout.link_angles.start, "offsets into x"),
            "UWSNAKE_X_POSITION": (layout.position.start, ""),
            "UWSNAKE_X_LINK_RATES": (layout.link_rates.start, ""),
            "UWSNAKE_X_VELOCITY": (layout.velocity.start, ""),
            "UWSNAKE_R_JOINT_ANGLES": (0, "offsets into r"),
            "UWSNAKE_R_JOINT_RATES": (k, ""),
            "UWSNAKE_R_JOINT_ACCELERATIONS": (2 * k, ""),
        }
        if self.bias is not None:
            macros["UWSNAKE_R_HEADING"] = (3 * k, "")
        defines = [
            f"#define {macro} {value}" + (f" /* {doc} */" if doc else "")
            for macro, (value, doc) in macros.items()
        ]
        members = [
            f"    double z[{max(self.q, 1)}]; /* state of the linear part"
            + (" (unused: static controller)" if self.q == 0 else "")
            + " */",
            "    double work[UWSNAKE_WORK_SIZE]; /* [z; phi; dphi; r (; u_nu)] of the step */",
        ]
        if self.bias is not None:
            members += [
                "    double heading_filtered; /* varphi_hat for the next step [rad] */",
                "    double nu; /* bias of the last step [rad] */",
            ]
            if self.p:
                members.append(f"    double generator[{self.p}]; /* state of the nu generator */")
        return "\n".join(
            lines
            + [
                "#ifndef UWSNAKE_CONTROLLER_H",
                "#define UWSNAKE_CONTROLLER_H",
                "",
                *defines,
                "",
                "#ifdef __cplusplus",
                'extern "C" {',
                "#endif",
                "",
                "typedef struct uwsnake_controller {",
                *members,
                "} uwsnake_controller;",
                "",
                "void uwsnake_controller_reset(uwsnake_controller *c, const double *x0);",
                "void uwsnake_controller_step(uwsnake_controller *c, double t, const double *x,",
                "                             const double *r, double *u);",
                "",
                "#ifdef __cplusplus",
                "}",
                "#endif",
                "",
                "#endif /* UWSNAKE_CONTROLLER_H */",
                "",
            ]
        )

    def _describe(self) -> str:
        name = type(self.controller).__name__
        linear = self.controller.joint if self.bias is not None else self.controller
        what = (
            f"{name} around its {type(linear).__name__}"
            if self.bias is not None
            else f"{name}, linear time-invariant"
        )
        return (
            f"{what}; the linear part is its LinearForm as one step matrix "
            f"[u; z+] = M [z; phi; dphi; r_joint"
            + ("; u_nu" if self.bias is not None else "")
            + f"] ({self.step.shape[0]} x {self.step.shape[1]}, {self.step.nonzeros} non-zeros, "
            f"phi = D theta, dphi = D dtheta), z0 = Z0 [phi0; dphi0]."
        )

    # ------------------------------------------------------------------------- source
    def source(self) -> str:
        """The text of the source file.

        Returns
        -------
        str
            The C99 source: the compressed tables and the reset and step functions.
        """
        q, k, index = self.q, self.k, self.index
        out = [
            f"/* {SOURCE_NAME}: generated by uwsnake export-c. Do not edit. */",
            f'#include "{HEADER_NAME}"',
        ]
        if self.bias is not None:
            out.append("#include <math.h>")
        out += [
            "",
            f"#define UWSNAKE_STEP_ROWS {self.step.shape[0]} /* [u; z+] */",
            f"#define UWSNAKE_IN_JOINT_STATE {q} /* offsets into the work vector */",
            f"#define UWSNAKE_IN_REFERENCE {q + 2 * k}",
        ]
        if self.bias is not None:
            out.append(f"#define UWSNAKE_IN_BIAS_TORQUE {q + 5 * k}")
        out += [
            "",
            "/* Step matrix in compressed rows: rows [u; z+], non-zero entries only. */",
            self.step.to_c("uwsnake_step", index=index),
        ]
        if q:
            out += [
                "/* Reset matrix Z0 (z0 = Z0 [phi0; dphi0]) in compressed rows. */",
                self.reset.to_c("uwsnake_reset", index=index),
            ]
        if self.bias is not None:
            out += [self.bias.constants]
        out += [_JOINT_STATE, _product(index)]
        if self.bias is not None:
            out.append(self.bias.function)
        out += [self._reset_function(), self._step_function()]
        return "\n".join(out)

    def _reset_function(self) -> str:
        body = []
        if self.q:
            body += [
                "    uwsnake_joint_state(x0, c->work);",
                "    uwsnake_product(uwsnake_reset_values, uwsnake_reset_columns, "
                "uwsnake_reset_row_start,",
                "                    0, UWSNAKE_CONTROLLER_STATES, c->work, c->z);",
            ]
        else:
            body.append("    c->z[0] = 0.0;")
        if self.bias is not None:
            body.append(self.bias.reset)
        else:
            body.append("    (void)x0;" if not self.q else "")
        return (
            "void uwsnake_controller_reset(uwsnake_controller *c, const double *x0)\n{\n"
            + "\n".join(line for line in body if line)
            + "\n}\n"
        )

    def _step_function(self) -> str:
        body = ["    double *v = c->work;", "    int i;", "    (void)t; /* time-invariant */"]
        if self.q:
            body += [
                "    for (i = 0; i < UWSNAKE_CONTROLLER_STATES; ++i) {",
                "        v[i] = c->z[i];",
                "    }",
            ]
        body += [
            "    uwsnake_joint_state(x, v + UWSNAKE_IN_JOINT_STATE);",
            "    for (i = 0; i < 3 * UWSNAKE_N_TORQUES; ++i) { /* phi_ref, dphi_ref, ddphi_ref */",
            "        v[UWSNAKE_IN_REFERENCE + i] = r[i];",
            "    }",
        ]
        if self.bias is not None:
            body.append("    uwsnake_bias(c, x, r, v + UWSNAKE_IN_BIAS_TORQUE);")
        body += [
            "    uwsnake_product(uwsnake_step_values, uwsnake_step_columns, "
            "uwsnake_step_row_start,",
            "                    0, UWSNAKE_N_TORQUES, v, u);",
        ]
        if self.q:
            body += [
                "    uwsnake_product(uwsnake_step_values, uwsnake_step_columns, "
                "uwsnake_step_row_start,",
                "                    UWSNAKE_N_TORQUES, UWSNAKE_STEP_ROWS, v, c->z);",
            ]
        return (
            "void uwsnake_controller_step(uwsnake_controller *c, double t, const double *x,\n"
            "                             const double *r, double *u)\n{\n"
            + "\n".join(body)
            + "\n}\n"
        )


def _comment(text: str, *, indent: str = "") -> list[str]:
    """``text`` as lines of a C block comment (`` * `` prefix), wrapped at 95 columns."""
    return [
        f" * {line}"
        for line in textwrap.wrap(
            text,
            width=92,
            initial_indent=indent,
            subsequent_indent=indent + "  ",
        )
    ]


_JOINT_STATE = """\
/* Joint state [phi; dphi] = [D theta; D dtheta]: joint i sits between links i and i + 1. */
static void uwsnake_joint_state(const double *x, double *y)
{
    int i;
    for (i = 0; i < UWSNAKE_N_TORQUES; ++i) {
        y[i] = x[UWSNAKE_X_LINK_ANGLES + i] - x[UWSNAKE_X_LINK_ANGLES + i + 1];
        y[UWSNAKE_N_TORQUES + i] = x[UWSNAKE_X_LINK_RATES + i] - x[UWSNAKE_X_LINK_RATES + i + 1];
    }
}
"""


def _product(index: str) -> str:
    """The C product ``out[i - first] = sum_j M[i, j] v[j]`` for ``first <= i < last``."""
    return f"""\
/* out[i - first] = sum_j M[i][j] v[j] for first <= i < last (M in compressed rows). */
static void uwsnake_product(const double *values, const {index} *columns,
                            const {index} *row_start, int first, int last,
                            const double *v, double *out)
{{
    int i;
    {index} j;
    for (i = first; i < last; ++i) {{
        double sum = 0.0;
        for (j = row_start[i]; j < row_start[i + 1]; ++j) {{
            sum += values[j] * v[columns[j]];
        }}
        out[i - first] = sum;
    }}
}}
"""
