"""Gap against contact: the same motor speed linearized inside the backlash gap and on a flank."""

from __future__ import annotations

from __future__ import annotations

import dataclasses

import numpy as np

from gtsctl.reprs import html_summary
from gtsctl.errors import GtsctlNumericalError
from gtsctl.linearization.operating_points import find_trim, plant_friction
from gtsctl.params import TABLE1, GearboxParams
from gtsctl.systems.plants import DEFAULT_V_STICK
from gtsctl.validation import shown
from gtsctl.vocabulary import new_form
from gtsctl.linearization.linearize import Linearization, kernel_rhs, linearize, linearize_trim
from gtsctl.linearization.realization import format_complex

__all__ = ['GapContactComparison', 'gap_vs_contact', 'gap_motor_trim']


# --------------------------------------------------------------------------------------
# gap versus contact
# --------------------------------------------------------------------------------------
def gap_motor_trim(plant: str, params: GearboxParams = TABLE1, *, omega_m: float = 1.0,
                   friction: str | None = None, q: float | None = None,
                   v_stick: float = DEFAULT_V_STICK) -> tuple[np.ndarray, float]:
    """A point inside the gap with the load at rest and the motor spinning steadily.

    x = (0, 0, q, omega_m) with q mid-gap by default, and the tau that makes omega_m' = 0
    (found from two kernel evaluations: omega_m' is affine in tau there).  It is a trim of
    the velocities (q drifts at omega_m while the gap is crossed), the natural place to
    linearize "in the gap" when omega_m = 0 is a friction discontinuity.

    Parameters
    ----------
    plant : {'smooth', 'hybrid4', 'physical'}
    params : GearboxParams
    omega_m : float
        Motor speed [rad/s].
    friction : str, optional
        Motor friction of the physical plant.
    q : float, optional
        Mesh angle inside the gap [rad] (default: mid-gap).
    v_stick : float
        Karnopp band of the Stribeck friction [rad/s].

    Returns
    -------
    x : ndarray (4,), tau : float [N m]

    See Also
    --------
    gap_vs_contact : linearizes here and at a contact trim.

    Examples
    --------
    >>> x, tau = gap_motor_trim("physical")      # Table 1: mid-gap q = (0.001 - 0.002)/2
    >>> x.tolist(), round(tau, 6)                # tau = c_m omega_m = 0.1 N m (viscous motor, free of the load)
    ([0.0, 0.0, -0.0005, 1.0], 0.1)
    """
    friction = plant_friction(plant, friction)
    p = params.vector()
    q = 0.5 * (params.alpha_r - params.alpha_l) if q is None else float(q)
    x = np.array([0.0, 0.0, q, float(omega_m)])
    d0 = kernel_rhs(plant, friction, x, 0.0, p, v_stick)[3]
    d1 = kernel_rhs(plant, friction, x, 1.0, p, v_stick)[3]
    if d1 == d0:
        raise GtsctlNumericalError(f"{plant} plant: omega_m' does not depend on tau at q = {shown(q)} rad")
    tau = -d0 / (d1 - d0)
    if abs(kernel_rhs(plant, friction, x, tau, p, v_stick)[3]) > 1e-9 * (1.0 + abs(d0)):
        raise GtsctlNumericalError(f"{plant} plant: omega_m' is not affine in tau at q = {shown(q)} rad")
    return x, float(tau)


@dataclasses.dataclass(frozen=True)
class GapContactComparison:
    """Linearizations of one plant inside the gap and in contact.

    Attributes
    ----------
    plant, friction : str
    gap : Linearization
        At :func:`gap_motor_trim` (motor spinning in the gap, load at rest).
    contact : Linearization
        At the steady-rotation trim :func:`~gtsctl.linearization.operating_points.find_trim` (right flank).

    See Also
    --------
    gap_vs_contact : builds it.

    Examples
    --------
    >>> cmp = gap_vs_contact("physical")
    >>> cmp.plant, cmp.friction, cmp.gap.model is not None
    ('physical', 'viscous', True)
    """

    plant: str
    friction: str
    gap: Linearization
    contact: Linearization

    def rows(self) -> list[dict]:
        """One dict per case: eigenvalues, poles, zeros, gain and whether theta_l responds."""
        out = []
        for name, lin in (("gap", self.gap), ("contact", self.contact)):
            for side, model in lin.models.items():
                g = model.transfer()
                out.append({"case": name + (f" [{side}]" if side else ""), "eigenvalues": model.eigenvalues,
                            "poles": g.poles, "zeros": g.zeros, "gain": g.gain, "responds": g.responds})
        return out

    def __repr__(self) -> str:
        lines = [f"GapContactComparison({self.plant}/{self.friction})"]
        for r in self.rows():
            tf = "theta_l/tau = 0 (no response)" if not r["responds"] else \
                f"poles {format_complex(r['poles'])}, zeros {format_complex(r['zeros'])}, gain {r['gain']:.6g}"
            lines.append(f"  {r['case']:8s} eig {format_complex(r['eigenvalues'])}; {tf}")
        return "\n".join(lines)

    def _repr_html_(self) -> str:
        rows = {}
        for r in self.rows():
            rows[r["case"]] = ("theta_l/tau = 0 (no response)" if not r["responds"] else
                               f"poles {format_complex(r['poles'])}, gain {r['gain']:.6g}")
        return html_summary(f"{self.plant} ({self.friction}): gap vs contact", rows)

    def plot(self, ax=None):
        """Bode plots of theta_l/tau in the gap and in contact, on one pair of axes."""
        ax = self.gap.plot(ax=ax, label=f"{self.plant} gap")
        ax = self.contact.plot(ax=ax, label=f"{self.plant} contact")
        w = self.contact.states[3]
        ax[0].set_title(f"{self.plant} ({self.friction} friction): theta_l/tau in the gap and in contact, "
                        f"omega_m = {w:.3g} rad/s", fontsize="medium")
        return ax


@new_form("gap_vs_contact(plant, params, *, omega_m=1.0, ..., jacobian='analytic')", renamed={"method": "jacobian"})
def gap_vs_contact(plant: str, params: GearboxParams = TABLE1, *, omega_m: float = 1.0,
                   friction: str | None = None, jacobian: str = "analytic") -> GapContactComparison:
    """Linearize ``plant`` inside the gap and in contact at motor speed ``omega_m`` [rad/s].

    In the gap the exact-dead-zone plants decouple (theta_l/tau = 0); in contact the
    physical plant is a two-mass spring with stiffness k_r (right flank) and the hybrid4
    plant a rigid inertia J_m + J_l/k_g^2.  The smooth model has no gap to speak of with
    Table 1 (its Ts' ~ (k_r + k_l)/2 mid-gap; see ``analysis/gap_stiffness.py``).

    Parameters
    ----------
    plant : {'smooth', 'hybrid4', 'physical'}
    params : GearboxParams
    omega_m : float
        Motor speed of both points [rad/s].
    friction : str, optional
        Motor friction of the physical plant.
    jacobian : {'analytic', 'numeric'}
        As :func:`gtsctl.linearization.linearize.linearize`.

    Returns
    -------
    GapContactComparison
        ``.gap`` and ``.contact`` linearizations; ``.plot()`` draws both Bode plots.

    See Also
    --------
    gap_motor_trim, gtsctl.linearization.realization.tau_to_theta_l

    Examples
    --------
    >>> from gtsctl.linearization.realization import tau_to_theta_l
    >>> cmp = gap_vs_contact("physical")
    >>> tau_to_theta_l(cmp.gap.model.sys).responds      # in the gap the load does not feel tau
    False
    >>> [complex(round(p.real, 3), round(p.imag, 3)) for p in tau_to_theta_l(cmp.contact.model.sys).poles][:2]
    [(-6.667+0j), (-1.786+4.515j)]
    """
    friction = plant_friction(plant, friction)
    xg, tg = gap_motor_trim(plant, params, omega_m=omega_m, friction=friction)
    gap = linearize(plant, xg, tg, params=params, friction=friction, jacobian=jacobian)
    trim = find_trim(plant, params=params, omega_m=omega_m, friction=friction)
    contact = linearize_trim(trim, jacobian=jacobian)
    return GapContactComparison(plant, friction, gap, contact)
