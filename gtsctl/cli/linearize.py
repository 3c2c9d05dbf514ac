"""``gtsctl linearize``: Jacobians of a plant at a point, or why there are none."""

from __future__ import annotations

import argparse

import numpy as np

from gtsctl.errors import GtsctlInputError
from gtsctl.linearization.linearize import LIN_OUTPUTS, JACOBIANS, LinearModel, linearize, linearize_trim
from gtsctl.linearization.operating_points import find_trim
from gtsctl.systems.plants import FRICTION_MODELS, PLANT_KINDS, STATE_NAMES
from ._common import add_params_option, finite_float, float_vector, params_from_args, print_json

__all__ = ["add_parser", "run"]

EPILOG = """\
examples:
  gtsctl linearize --plant physical --at 0,0.2,0.017,1 --tau 0.1048
      contact on the right flank at the steady rotation omega_m = 1 rad/s
  gtsctl linearize --plant physical --at 0,0,0,1 --trim --json
      fails (exit 3): a trim guessed inside the gap; use --at 0,0,0.01,1 --trim
  gtsctl linearize --plant smooth --at 0,0,0,0 --json
      omega_m = 0 is a Coulomb jump: JSON has nondifferentiable and one_sided

The JSON object has A, B, C, D (outputs theta_l, omega_l, theta_m, omega_m, q, T_mesh),
eigenvalues as [re, im] pairs, nondifferentiable (false, or the list of reasons) and,
where not differentiable, one_sided: side -> {A, B, C, D, eigenvalues, xdot, ...}.
"""


def add_parser(sub) -> None:
    p = sub.add_parser(
        "linearize",
        help="linearize a plant at a point (flags non-differentiable points)",
        description="Linearize a GTS plant at (x, tau): A, B, C, D, eigenvalues and the "
                    "transfer function tau -> theta_l.  At a switching surface (dead-zone "
                    "corner, omega_m = 0 with Coulomb friction, |omega_m| = v_sw, ...) it says "
                    "so and gives the one-sided linearizations.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--plant", required=True, choices=PLANT_KINDS, help="plant model")
    p.add_argument("--at", required=True, type=float_vector(4), metavar="THL,WL,THM,WM",
                   help="state theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s]")
    p.add_argument("--tau", type=finite_float, default=0.0, metavar="T", help="motor torque [N m] (default 0)")
    p.add_argument("--friction", choices=FRICTION_MODELS, default=None,
                   help="motor friction of the physical plant (default viscous; hybrid4/smooth: two-line)")
    p.add_argument("--jacobian", choices=JACOBIANS, default="analytic",
                   help="analytic Jacobians (default) or central differences with a relative step (a warning "
                        "if they disagree with the analytic ones)")
    p.add_argument("--method", default=None, help=argparse.SUPPRESS)  # the old name of --jacobian: one line
    p.add_argument("--trim", action="store_true",
                   help="first solve the velocity trim (find_operating_point) keeping theta_l and omega_m "
                        "of --at; its q = theta_m - k_g theta_l is the initial guess; --tau is ignored")
    add_params_option(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.method is not None:
        raise GtsctlInputError(f"--method {args.method} is an old form: the new form is --jacobian {args.method} "
                               "(method names the integrator; docs/vocabulary.md)")
    prm = params_from_args(args)
    x = args.at
    trim = None
    if args.trim:
        trim = find_trim(args.plant, params=prm, omega_m=x[3], theta_l=x[0], q_guess=x[2] - prm.k_g * x[0],
                         friction=args.friction)
        lin = linearize_trim(trim, jacobian=args.jacobian)
    else:
        lin = linearize(args.plant, x, args.tau, params=prm, friction=args.friction, jacobian=args.jacobian)
    if args.json:
        out = lin.to_dict()
        out["trim"] = trim.to_dict() if trim is not None else None
        print_json(out)
        return 0
    _print_human(lin, trim)
    return 0


def _vec(v) -> str:
    return "[" + ", ".join(f"{float(a):.6g}" for a in np.asarray(v).reshape(-1)) + "]"


def _complex(z) -> str:
    return "[" + ", ".join(f"{v.real + 0.0:.6g}{v.imag:+.6g}j" if v.imag else f"{v.real + 0.0:.6g}"
                           for v in np.asarray(z, dtype=complex)) + "]"


def _matrix(name: str, M, rows=None) -> list[str]:
    M = np.asarray(M, dtype=float)
    lines = [f"{name} ="]
    for i, row in enumerate(M):
        label = f"{rows[i]:>8s} " if rows else "  "
        lines.append(label + "  ".join(f"{v + 0.0:12.6g}" for v in row))
    return lines


def _model_lines(m: LinearModel, indent: str = "") -> list[str]:
    g = m.transfer()
    lines = _matrix("A", m.sys.A, STATE_NAMES) + _matrix("B", m.sys.B, STATE_NAMES)
    lines += _matrix("C", m.sys.C, LIN_OUTPUTS) + _matrix("D", m.sys.D, LIN_OUTPUTS)
    lines.append(f"eigenvalues [1/s]: {_complex(m.eigenvalues)}")
    lines.append(str(g))
    if g.responds:
        lines.append(f"  poles {_complex(g.poles)}, zeros {_complex(g.zeros)}, high-frequency gain {g.gain:.6g}")
    return [indent + line for line in lines]


def _print_human(lin, trim) -> None:
    lines = [f"{lin.plant} plant ({lin.friction} friction), {lin.jacobian} linearization"]
    if trim is not None:
        lines.append(f"trim: {trim.kind}, tau = {trim.tau:.6g} N m, residual {trim.residual:.2g}")
    lines.append("at " + ", ".join(f"{n}={v:.6g}" for n, v in zip(STATE_NAMES, lin.states))
                 + f"; tau={lin.tau:.6g} N m  ({lin.mode})")
    lines.append(f"xdot = {_vec(lin.xdot)}")
    if lin.model is not None:
        lines.append("differentiable here")
        lines += _model_lines(lin.model)
    else:
        lines.append("NOT differentiable here:")
        lines += [f"  - {r}" for r in lin.nondifferentiable]
        lines.append(f"one-sided linearizations (band {lin.band:.2g}):")
        for side, m in lin.one_sided.items():
            lines.append(f"[{side}] at {_vec(m.states)}, tau={m.tau:.6g}, xdot = {_vec(m.xdot)}")
            lines += _model_lines(m, indent="    ")
    print("\n".join(lines))
