"""Write the seven lab notebooks (without outputs) from the cell lists below.

``python notebooks/make_labs.py`` writes the student set into ``notebooks/``;
``python notebooks/make_labs.py --solutions DIR`` writes the instructor's set, the same labs
with every answer filled in (``SOLUTIONS``), into ``DIR``.

The labs are edited here and regenerated with ``python notebooks/make_labs.py``, so that a
review sees plain Python and Markdown; ``tests/test_labs_notebooks.py`` checks that the
committed ``.ipynb`` files are what this script writes and that they carry no outputs.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import nbformat

HERE = Path(__file__).resolve().parent

SETUP = """\
import numpy as np
import matplotlib.pyplot as plt
import gtsctl
from gtsctl.labs import quick
from gtsctl.labs import checks
QUICK = quick()  # False: the full runs (True only shortens a few long studies)"""

LABS: dict[str, list[tuple[str, str]]] = {}

LABS["lab1_backlash_friction"] = [
    ("md", """\
# Lab 1 — Modelling backlash and friction

A geared transmission has two nonlinearities between the motor and the load:

* **backlash**: the teeth only push once the mesh angle `q = theta_m - k_g theta_l` has crossed a gap,
  `-alpha_l <= q <= alpha_r`. The paper models the mesh torque with the dead zone `Dead(q)` (eq. 2), which has
  corners, and replaces it for the controller design by the smooth `Ts(q)` (eq. 12), whose softness is `rho`;
* **friction** on the motor: the Stribeck curve (eq. 3) falls from the static level `F_s` to the Coulomb level
  `F_c` and then rises with `F_v`; the paper replaces it by two straight lines `d1`, `d2` (eqs. 4-7) that meet at
  the switching speed `v_sw` (eq. 6). At rest the motor **sticks** until the applied torque exceeds the
  breakaway level.

You will compare the models, see what `rho` does, and find where the lines meet.

**Objectives.** After this lab you can
* evaluate the dead zone `Dead(q)` (eq. 2) and its smooth version `Ts(q)` (eq. 12) by hand, and say what `rho` does;
* find the switching speed of two friction lines (eq. 6);
* state the stiction rule: which torque starts a motor from rest;
* write the gearbox's update function from its equations and build it as a python-control `ct.nlsys`.

**Prerequisites.** Newton's law for a rotating body; piecewise functions; Python with numpy and matplotlib.

**Time.** About 60 minutes.

Where gtsctl uses another form than the paper prints, the lab says so and names the entry of
[docs/errata.md](../docs/errata.md) (the paper's typos, corrected and explained)."""),
    ("md", r"""## The models on the page

The dead zone (eq. 2) and its smooth approximation (eq. 12), with the mesh angle $q = \theta_m - k_g \theta_l$:

$$
\mathrm{Dead}(q) = \begin{cases} k_r\,(q - \alpha_r), & q \ge \alpha_r \\ 0, & -\alpha_l < q < \alpha_r \\
k_l\,(q + \alpha_l), & q \le -\alpha_l \end{cases}
\qquad
T_s(q) = \frac{1}{\rho}\,\ln\frac{1 + e^{\rho k_r (q - \alpha_r)}}{1 + e^{-\rho k_l (q + \alpha_l)}}
$$

The Stribeck friction of the motor (eq. 3, as corrected in erratum E1), for a sliding speed $v \ne 0$:

$$
F(v) = \left(F_c + (F_s - F_c)\, e^{-|v|/v_s}\right) \operatorname{sign}(v) + F_v\, v ,
$$

and at $v = 0$ the motor is stuck while the applied torque satisfies $|\tau| \le F_s$ (the friction then equals
the applied torque). The two-line model (eqs. 4-7, erratum E3) replaces $F$ by straight lines,

$$
F(v) = a_i \operatorname{sign}(v) + b_i\, v, \qquad i = 1 \text{ for } |v| \le v_{sw}, \quad i = 2 \text{ for } |v| > v_{sw},
$$

where the switching speed $v_{sw}$ (eq. 6) is the speed at which the lines $d_1$ and $d_2$ meet."""),
    ("code", SETUP),
    ("code", """\
p = gtsctl.TABLE1
p"""),
    ("md", """\
## The dead zone and its smooth approximation

`gtsctl.models.backlash` has both functions. The plot spans a few gap widths (the shaded band is the gap,
`-alpha_l <= q <= alpha_r`) and draws `Ts` for three values of the softness `rho`."""),
    ("code", """\
from gtsctl.models.backlash import dead_zone, smooth_dead_zone

q = np.linspace(-0.012, 0.012, 801)
fig, ax = plt.subplots(figsize=(6, 3.5))
ax.plot(q, dead_zone(q, p.k_r, p.k_l, p.alpha_r, p.alpha_l), "k", label="Dead(q), eq. 2")
for rho in (5.0, 20.0, 200.0):
    ax.plot(q, smooth_dead_zone(q, p.k_r, p.k_l, p.alpha_r, p.alpha_l, rho), "--", label=f"Ts(q), rho = {rho:g}")
ax.axvspan(-p.alpha_l, p.alpha_r, color="0.9")
ax.set_xlabel("q [rad]"); ax.set_ylabel("mesh torque [N m]"); ax.legend(fontsize="small");"""),
    ("md", """\
`Ts` is within `ln(2)/rho` of `Dead` everywhere. How close it really is depends on how wide the gap is compared
with `1/(rho k)`. The cell below measures the worst error for Table 1:"""),
    ("code", """\
for rho in (5.0, 20.0, 200.0):
    err = smooth_dead_zone(q, p.k_r, p.k_l, p.alpha_r, p.alpha_l, rho) - dead_zone(q, p.k_r, p.k_l, p.alpha_r, p.alpha_l)
    print(f"rho = {rho:6g} 1/(N m): max |Ts - Dead| = {np.max(np.abs(err)):.2e} N m, bound ln2/rho = {np.log(2) / rho:.2e} N m, "
          f"slope Ts' at q = 0: {np.gradient(smooth_dead_zone(q, p.k_r, p.k_l, p.alpha_r, p.alpha_l, rho), q)[400]:.3f} N m/rad")"""),
    ("md", """\
With Table 1's narrow gap, the printed slope of `Ts` in the middle of the gap is close to `(k_r + k_l)/2`
for every `rho` above: the smooth model hardly has a gap at all. Explore `rho` and the gap width (a factor on `alpha_r`, `alpha_l`):"""),
    ("code", """\
from gtsctl.labs.explore import BacklashExplorer, FrictionExplorer

backlash = BacklashExplorer()
backlash.widget()"""),
    ("code", """\
backlash.set(rho=200.0, gap=3.0)  # moves the sliders above, as you would"""),
    ("md", """\
## Stribeck friction and its two lines

`gtsctl.params.two_line_from_stribeck` draws the two tangents of eq. 4-5: `d1` at `v = 0+`, `d2` at a high speed.
With the Stribeck parameters that gtsctl chose for Table 1 (erratum E2), they are the paper's lines. (For Table 1 this makes two different quantities equal: the Stribeck speed `v_s` and the
switching speed `v_sw`; the exercises use other numbers so that you can tell them apart.)"""),
    ("code", """\
friction = FrictionExplorer()
friction.widget()"""),
    ("code", """\
print("Table 1 lines: a1 = %.4g, b1 = %.4g, a2 = %.4g, b2 = %.4g" % (p.a1, p.b1, p.a2, p.b2))
print("fitted lines:  a1 = %(a1).4g, b1 = %(b1).4g, a2 = %(a2).4g, b2 = %(b2).4g" % friction.info)"""),
    ("md", """\
## Stiction

At rest the friction holds any applied torque up to the breakaway level (erratum E1
corrects the paper's condition).
`gtsctl.models.friction.stribeck_friction(v, applied, ...)` returns the friction torque given the speed and the
applied torque. Sweep the applied torque at rest:"""),
    ("code", """\
from gtsctl.models.friction import stribeck_friction

applied = np.linspace(0.0, 2.5, 251)
held = np.array([stribeck_friction(0.0, a, p.F_c, p.F_s, p.F_v, p.v_s) for a in applied])
fig, ax = plt.subplots(figsize=(5, 3))
ax.plot(applied, held); ax.plot(applied, applied, "k:", lw=0.8)
ax.set_xlabel("applied torque at rest [N m]"); ax.set_ylabel("friction at v = 0 [N m]")
ax.set_title("Table 1: where does the friction stop holding the applied torque?", fontsize="medium");"""),
    ("md", """\
## Exercises

Each check says *right* or *not yet*, with a hint. Replace the `None`s."""),
    ("code", """\
# 1. Dead(q) at q = 0.011 rad for Table 1, by hand from eq. 2 [N m]
answer_dead = None
checks.check_dead_zone(answer_dead, q=0.011)"""),
    ("code", """\
# 2. Ts(alpha_r) - Dead(alpha_r) for rho = 20, by hand from eq. 12 [N m]
answer_kink = None
checks.check_smooth_kink_error(answer_kink, rho=20.0)"""),
    ("code", """\
# 3. another gearbox has the lines a1 = 1.2 N m, b1 = -1.5 N m s/rad, a2 = 0.5 N m, b2 = 0.12 N m s/rad.
#    Where do its lines d1 and d2 meet? [rad/s]
answer_v_sw = None
checks.check_switching_speed(answer_v_sw, params=p.replace(a1=1.2, b1=-1.5, a2=0.5, b2=0.12))"""),
    ("code", """\
# 4. a motor whose Stribeck curve has F_s = 1.8 N m (Table 1 otherwise, so its line d1 still has a1 = 1.5 N m):
#    the smallest constant torque that starts it from rest, teeth apart [N m]
answer_breakaway = None
checks.check_breakaway_torque(answer_breakaway, params=p.replace(F_s=1.8))"""),
    ("md", r"""Exercise 5 is code: the whole gearbox as a python-control system. With the state
$x = (\theta_l, \omega_l, \theta_m, \omega_m)$, the input $\tau$ and viscous motor friction $F(\omega_m) = c_m\,\omega_m$,
the two inertias of eq. 1 are coupled by the mesh torque $T = \mathrm{Dead}(q)$ of eq. 2, $q = \theta_m - k_g \theta_l$:

$$
\dot\theta_l = \omega_l, \qquad J_l\,\dot\omega_l = k_g\,T - c_l\,\omega_l, \qquad
\dot\theta_m = \omega_m, \qquad J_m\,\dot\omega_m = \tau - T - c_m\,\omega_m .
$$

The motor feels $-T$, the load $+k_g T$ through the gears. Write the update function `updfcn(t, x, u, params)`
the way python-control wants it (`params` is a dict: `params['J_m']`, ...), and build the system with
`ct.nlsys` with named states and input. The check evaluates your system at a few states, in the gap and on both
flanks, for Table 1 and for another gearbox that it passes as `params=`."""),
    ("code", """\
# Exercise 5 (complete the code): the gearbox of eq. 1 (viscous motor friction) as a ct.nlsys
import control as ct
from gtsctl.models.backlash import dead_zone


def gearbox_update(t, x, u, params):
    \"\"\"x' = (theta_l', omega_l', theta_m', omega_m') of eq. 1 at the state x, input u = [tau] [N m].\"\"\"
    theta_l, omega_l, theta_m, omega_m = x
    tau = u[0]
    dx = None  # your code: q, the mesh torque T = Dead(q) (eq. 2), then the four rows of eq. 1
    return dx


gearbox = None  # your code: ct.nlsys of gearbox_update: states 'theta_l', 'omega_l', 'theta_m', 'omega_m', input 'tau', params=p.to_dict()
checks.check_update_code(gearbox_update, gearbox)"""),
    ("md", """\
## Summary

* The dead zone `Dead(q)` (eq. 2) is zero inside the gap and has the flank slopes outside; `Ts(q)` (eq. 12)
  rounds its corners over a width of about `1/(rho k)` and stays within `ln(2)/rho` of it.
* With Table 1's narrow gap that width is much larger than the gap: the smooth model has practically no gap
  (erratum E15).
* Two straight lines (eqs. 4-7) replace the Stribeck curve; they meet at the switching speed of eq. 6.
* At rest the Stribeck friction holds the applied torque up to the static level: stiction (erratum E1).
* A model in python-control is an update function `updfcn(t, x, u, params)` handed to `ct.nlsys` with named
  states and inputs; its parameters stay a dict, so one system serves every gearbox."""),
]

LABS["lab2_fl_design"] = [
    ("md", """\
# Lab 2 — Feedback linearization and pole placement

The smooth model (eqs. 13-18) is `x' = f(x) + g(x) tau` with the output `y = theta_l = x1`. Differentiate `y`
until `tau` appears: the number of derivatives is the **relative degree**. If it equals the order (4), the
coordinates `z = (y, y', y'', y''')` turn the plant into a chain of four integrators `z1'''' = v` (eq. 28), and
the law `tau = (v - Lf^4 h)/(Lg Lf^3 h)` (eqs. 23-27) makes it exact. The outer loop `v = -k z + M r` (eq. 29)
then places the four poles of the chain (eqs. 30-31).

**Objectives.** After this lab you can
* find the relative degree of a nonlinear system from its Lie derivatives;
* compute the outer-loop gains `k` and `M` for given poles by hand;
* explain why `ct.place` refuses a repeated pole, and what the poles do to speed and torque.

**Prerequisites.** Lab 1; state space and pole placement for linear systems; derivatives along a vector field.

**Time.** About 60 minutes."""),
    ("code", SETUP),
    ("code", """\
# Exercise 1 (answer before you run the next cells): the relative degree of the smooth model from tau to theta_l
answer_degree = None
checks.check_relative_degree(answer_degree)"""),
    ("md", r"""## The law on the page

With the state $x = (\theta_l, \omega_l, \theta_m, \omega_m)$ the smooth model is $\dot x = f(x) + g(x)\,\tau$,
$y = h(x) = \theta_l$ (eq. 20, erratum E10). The Lie derivatives are $L_f h = \nabla h \cdot f$ and
$L_g L_f^k h = \nabla (L_f^k h) \cdot g$. With relative degree 4 the coordinates $z_{i+1} = L_f^i h$ give

$$
\dot z_1 = z_2,\quad \dot z_2 = z_3,\quad \dot z_3 = z_4,\quad \dot z_4 = L_f^4 h + L_g L_f^3 h\;\tau ,
$$

and the linearizing law (eqs. 23-27, as corrected in erratum E12 and erratum E13) and the outer loop (eq. 29) are

$$
\tau = \frac{v - L_f^4 h(x)}{L_g L_f^3 h(x)}, \qquad v = -k\,z + M\,r = -(k_1 z_1 + k_2 z_2 + k_3 z_3 + k_4 z_4) + M\,r ,
$$

so that $z_1^{(4)} = v$ (eq. 28)."""),
    ("md", """\
## Lie derivatives, symbolically

`gtsctl.design.fl_symbolic` builds the law with sympy from `f`, `g`, `h` and checks the hand-derived law of
`gtsctl.models.fl_law`. Count the zero `Lg Lf^k h`:"""),
    ("code", """\
from gtsctl.design.fl_symbolic import smooth_model_symbolic, lie_derivative

model = smooth_model_symbolic()
fl = model.fl()
print("relative degree:", fl.relative_degree, "; internal dynamics of order", fl.internal_dynamics_order)"""),
    ("md", """\
## k and M by hand, against `design_outer_loop`

For poles `p_i`, `prod(s - p_i) = s^4 + c3 s^3 + c2 s^2 + c1 s + c0` and `k = [c0, c1, c2, c3]`, `M = c0`.
`gtsctl design --poles -3` at the shell prints the same as the library call:"""),
    ("code", """\
design = gtsctl.design_outer_loop(-3)
design"""),
    ("code", """\
from gtsctl.cli import main as gtsctl_cli   # the same as `gtsctl design --poles -3` at the shell

status = gtsctl_cli(["design", "--poles", "-3"])"""),
    ("md", """\
## The repeated-pole trap of `ct.place`

Before you run the cell below: can python-control's `place` put all four poles of this single-input chain at -3?"""),
    ("code", """\
# Exercise 3 (answer before the next cell): does ct.place accept four poles at -3 for this chain? (True / False)
answer_place = None
checks.check_place_repeated(answer_place)"""),
    ("md", """\
`ct.place` uses scipy's `place_poles`, which cannot put one pole more than `rank(B)` times:"""),
    ("code", """\
import control as ct
from gtsctl.design.outer_loop import chain_matrices

A, b, c = chain_matrices()
try:
    ct.place(A, b, [-3, -3, -3, -3])
except ValueError as exc:
    print("ct.place:", exc)
print("ct.acker:", np.asarray(ct.acker(A, b, [-3, -3, -3, -3])).ravel(), "  design_outer_loop:", design.k)"""),
    ("md", """\
## What the poles do to speed and torque

The slider re-simulates the smooth plant under its own FL law with the compiled, event-exact
`gtsctl.FastClosedLoop` on every change."""),
    ("code", """\
from gtsctl.labs.explore import PoleExplorer

poles = PoleExplorer()
poles.widget()"""),
    ("code", """\
fig, ax = plt.subplots(2, 1, sharex=True, figsize=(7, 4.5))
for pole in (1.5, 3.0, 6.0):
    poles.set(pole=pole)  # moves the slider above; its lines are drawn here side by side
    print(f"poles at -{pole:g}: settling {poles.info['settling_time']:.2f} s, "
          f"max |tau| {poles.info['peak_torque']:.3g} N m at t = {poles.info['peak_time']:.2f} s")
    ax[0].plot(*poles.line_data("theta_l"), label=f"poles at -{pole:g}")
    ax[1].plot(*poles.line_data("tau"), lw=0.8)
ax[0].set_ylabel("theta_l [rad]"); ax[0].legend(fontsize="small")
ax[1].set_ylabel("tau [N m]"); ax[1].set_xlabel("t [s]");"""),
    ("md", """\
Faster poles settle sooner and ask for more torque. Where the largest torque comes depends on the poles: look
at the times printed above (with poles at -3 it is not at the start).

With poles at -6, look at the torque once the load has arrived: it **chatters** between about `+a1` and `-a1`.
The motor speed `omega_m` then hovers at 0, and the law's friction compensation `a_i sign(omega_m)`
(eqs. 25-27) switches sign at every tiny crossing of zero, although the motor hardly moves. The FL law is
exact for the smooth model, but a `sign()` in it makes the torque discontinuous exactly where a positioning loop
ends up: at rest. Lab 6 comes back to this knife edge.

The linear chain alone shows the time scaling:"""),
    ("code", """\
fig, ax = plt.subplots(figsize=(6, 3))
for pole in (1.5, 3.0, 6.0):
    gtsctl.design_outer_loop(-pole).plot(ax=ax, t_final=8.0)
ax.set_title("outer loop step responses");"""),
    ("md", "## Exercises (exercises 1 and 3 are above, before the cells that answer them)"),
    ("code", """\
# 2. k = [k1, k2, k3, k4] and M for poles -1, -2, -3, -4, by hand (not with design_outer_loop)
answer_k, answer_M = None, None
checks.check_gains(answer_k, answer_M, poles=[-1, -2, -3, -4])"""),
    ("code", """\
# Exercise 5 (complete the code): the outer-loop gains for any four poles, as a function
# (with ct.place, or by hand from the characteristic polynomial; the check tries four poles at -3 too)
def outer_gains(poles):
    \"\"\"k = [k1, k2, k3, k4] and M that put the closed chain's poles at ``poles`` (4 complex) [1/s].\"\"\"
    k, M = None, None  # your code
    return k, M


checks.check_gains_code(outer_gains)"""),
    ("code", """\
# 4. settling time of the chain with poles at -6 divided by that with poles at -3
answer_ratio = None
checks.check_settling_ratio(answer_ratio)"""),
    ("md", """\
## Summary

* The smooth model has relative degree 4 from `tau` to `theta_l`, its order: feedback linearization is exact
  and leaves no internal dynamics; the law divides by `Lg Lf^3 h` (eq. 23, erratum E12).
* The outer loop `v = -k z + M r` puts the chain's poles where `prod(s - p_i)` says (eqs. 29-31); `ct.place`
  refuses a pole repeated more than `rank(B)` times, the coefficients do not.
* Faster poles settle sooner (times scale as `1/p`) and ask for more torque; the friction compensation's
  `sign(omega_m)` makes the torque chatter when the motor comes to rest."""),
]

LABS["lab3_hybrid_switching"] = [
    ("md", """\
# Lab 3 — Hybrid and smooth models, and counting switches

The four-rule model `hybrid4` (eqs. 8-11) has discrete **modes**: teeth apart or in contact, and the friction line
`d1` or `d2`. A mode changes when a **guard** crosses zero (the gap closes, `|omega_m|` passes `v_sw`). When the
teeth meet, the model has a plastic **impact**: the motor and the load take a common speed. The smooth model
(eqs. 13-18) has only the two friction lines: the paper's argument for "fewest switchings".

How many switches a run has depends on *how you simulate it*: an event-driven simulator finds every crossing by
root finding; a simulation read off a grid of samples only sees sign changes between them.

**Objectives.** After this lab you can
* name the modes of the hybrid model and the guards that switch them;
* compute the speeds after a plastic impact, and write the impact as the reset map of the hybrid model;
* tell an exact switch count from one read off samples.

**Prerequisites.** Lab 1; momentum and impacts; numerical integration of ODEs.

**Time.** About 55 minutes."""),
    ("code", SETUP),
    ("md", r"""## The model on the page

With $q = \theta_m - k_g \theta_l$ and the two-line motor friction $F(\omega_m) = a_i \operatorname{sign}(\omega_m) +
b_i\, \omega_m$ (eq. 7, line $i = 1$ for $|\omega_m| \le v_{sw}$), `hybrid4` (eqs. 8-11) has two regimes.

Teeth apart ($-\alpha_l < q < \alpha_r$), two free bodies:

$$
J_l\, \dot\omega_l = -c_l\, \omega_l , \qquad J_m\, \dot\omega_m = \tau - F(\omega_m) .
$$

Teeth in contact, one rigid pair with $\omega_m = k_g\, \omega_l$ and the reflected inertia of erratum E4:

$$
\left(J_m + \frac{J_l}{k_g^2}\right) \dot\omega_m = \tau - F(\omega_m) - \frac{c_l\, \omega_l}{k_g} .
$$

The guards: $q$ reaches $\alpha_r$ or $-\alpha_l$ (the gap closes, with a plastic impact), $|\omega_m|$ crosses
$v_{sw}$ (the friction line changes), and the contact torque would change sign (the teeth separate)."""),
    ("code", """\
h4 = gtsctl.simulate("hybrid4")            # event-driven by default (engine='events')
sm = gtsctl.simulate("smooth")
h4"""),
    ("code", """\
from gtsctl.models.dynamics import describe_mode   # the mode names that h4.plot() uses

fig, ax = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
ax[0].plot(h4.t, h4.theta_l, label=f"hybrid4: {h4.switch_count} switches")
ax[0].plot(sm.t, sm.theta_l, "--", label=f"smooth: {sm.switch_count} switches")
ax[0].set_ylabel("theta_l [rad]"); ax[0].legend()
ax[1].step(h4.t, h4.mode, where="post")
codes = sorted(set(int(m) for m in h4.mode))
ax[1].set_yticks(codes, [describe_mode(m) for m in codes], fontsize="small")
ax[1].set_ylabel("hybrid4 mode"); ax[1].set_xlabel("t [s]");"""),
    ("md", """\
## The impact

The event engine's own record lists the guard crossings, among them the instants where the gap closes (and the
impact resets the speeds):"""),
    ("code", """\
from gtsctl.simulation.events import simulate_events, fl_feedback

law = fl_feedback(-3.0, 2.0, params=gtsctl.TABLE1)
ev = simulate_events("hybrid4", law, (2.0, 0.5, 10.0, 1.0), 10.0, params=gtsctl.TABLE1)
for e in ev.events:
    print(f"t = {e.t:.6f} s: {e.guard}")
print("gap closings:", sum("gap closes" in e.guard for e in ev.events))"""),
    ("md", """\
## Events against samples

The same loop integrated without events: the python-control system with `engine='ivp'` (scipy's adaptive
`solve_ivp`, which knows nothing of the guards), sampled on a grid. The solver steps over the second contact, and
the switch count is read off the samples. Before you run the next cell, answer exercise 2."""),
    ("code", """\
# Exercise 2 (answer before the next cell): whose switch count does not depend on the output grid: 'events' or 'ivp'?
answer_exact = None
checks.check_exact_switch_count(answer_exact)"""),
    ("md", """\
Watch the count change with the grid:"""),
    ("code", """\
for points in ((101, 1001) if QUICK else (101, 1001, 10001)):
    plain = gtsctl.simulate("hybrid4", engine="ivp", t_eval=points)
    print(f"ivp, {points:6d} samples: {plain.switch_count} switches counted, theta_l(10 s) = {plain.theta_l[-1]:.4f} rad")
print(f"events:               {h4.switch_count} switches,         theta_l(10 s) = {h4.theta_l[-1]:.4f} rad")"""),
    ("md", """\
## Explore the gap

The slider re-simulates both models, event-exact on the compiled engine (`gtsctl.FastClosedLoop`), for a
factor on the gap `alpha_r, alpha_l`."""),
    ("code", """\
from gtsctl.labs.explore import GapExplorer

gap = GapExplorer()
gap.widget()"""),
    ("code", """\
fig, ax = plt.subplots(figsize=(7, 3))
for factor in (1.0, 3.0):
    gap.set(gap=factor)  # moves the slider above
    ax.plot(*gap.line_data("q"), label=f"gap x{factor:g}: {gap.info['hybrid4_switches']} switches")
ax.set_xlabel("t [s]"); ax.set_ylabel("q of hybrid4 [rad]"); ax.legend(fontsize="small");"""),
    ("md", "## Exercises (exercise 2 is above, before the cell that answers it)"),
    ("code", """\
# 1. the motor speed right after a plastic impact with omega_l = 0.1 rad/s, omega_m = 2 rad/s before it [rad/s]
answer_impact = None
checks.check_impact_speed(answer_impact, omega_l=0.1, omega_m=2.0)"""),
    ("md", r"""Exercise 3 is code. A hybrid model is data: its modes, the fields in each, the guards and the **resets**
that a guard crossing applies. The event engine finds the instant where $q$ reaches a flank and then applies the
reset of the plastic impact; the state just after it, $x^+$, follows from the state just before it, $x^-$.
Write that reset for any state: the angles do not jump, the pair keeps its momentum seen from the motor shaft
(the load's inertia there is $J_l/k_g^2$, its speed $k_g\,\omega_l$; erratum E4), and after the impact the teeth
move together, $\omega_m^+ = k_g\,\omega_l^+$. The check tries several impacts, on both flanks and for another
gear ratio; `params` is a `GearboxParams` (`params.J_m`, ...)."""),
    ("code", """\
# Exercise 3 (complete the code): the reset map of the plastic impact, for any state just before it
def impact(x, params):
    \"\"\"The state (theta_l, omega_l, theta_m, omega_m) just after a plastic impact at x [rad, rad/s].\"\"\"
    theta_l, omega_l, theta_m, omega_m = x
    x_plus = None  # your code: the angles stay; the speeds from the momentum and the common motion after it
    return x_plus


checks.check_impact_code(impact)"""),
    ("md", """\
## Summary

* `hybrid4` (eqs. 8-11) has four modes: teeth apart or in contact, friction line `d1` or `d2`; a guard crossing
  zero switches the mode, and the gap closing is a plastic impact that keeps the momentum: a reset map
  that the event engine applies at the crossing.
* The smooth model (eqs. 13-18) switches only between the friction lines.
* An event-driven simulation finds every crossing; a count read off samples depends on the grid, and an
  integrator that does not know the guards can step over an impact and end elsewhere."""),
]

LABS["lab4_linearization"] = [
    ("md", """\
# Lab 4 — Linearization at operating points

A linear model holds near an operating point. For the GTS the interesting points are **trims** (equilibria, or a
steady rotation), and the trouble spots are the **kinks**: the corners of the dead zone and `omega_m = 0`, where
friction jumps. There gtsctl does not pretend: it says the plant is not differentiable and gives the one-sided
models. Inside the gap the load does not respond to the motor at all; in contact the plant is a two-mass spring.

**Objectives.** After this lab you can
* find a trim and linearize the plant there;
* say where the plant is not differentiable and what the one-sided models are;
* derive the gap's eigenvalues and the mesh frequency in contact by hand;
* compute a system's Jacobians by finite differences.

**Prerequisites.** Lab 1; Jacobians, eigenvalues and Bode plots of linear systems.

**Time.** About 50 minutes."""),
    ("code", SETUP),
    ("md", r"""## Linearization on the page

At an operating point $(x_0, \tau_0)$ where $\dot x = f(x, \tau)$ is differentiable, small deviations
$\delta x = x - x_0$, $\delta\tau = \tau - \tau_0$ follow

$$
\dot{\delta x} = A\, \delta x + B\, \delta\tau + f(x_0, \tau_0), \qquad
A = \left.\frac{\partial f}{\partial x}\right|_{x_0, \tau_0}, \quad B = \left.\frac{\partial f}{\partial \tau}\right|_{x_0, \tau_0},
$$

and at a trim $f(x_0, \tau_0) = 0$ (or, for a steady rotation, only the angles drift). The eigenvalues of $A$
are the local modes."""),
    ("code", """\
trim = gtsctl.find_trim("physical", omega_m=1.0)
trim"""),
    ("code", """\
lin = gtsctl.linearize("physical", trim.states, trim.tau)
print(lin)
print("eigenvalues:", np.round(lin.eigenvalues, 4))"""),
    ("md", """\
## A kink: the corner of the dead zone

At `q = alpha_r` the dead zone has slope 0 on one side and `k_r` on the other:"""),
    ("code", """\
p = gtsctl.TABLE1
corner = gtsctl.linearize("physical", [0.0, 0.0, p.alpha_r, 0.5], 0.0)
print("differentiable:", corner.differentiable)
for reason in corner.nondifferentiable:
    print("  ", reason)
for side, model in corner.one_sided.items():
    print(side, np.round(model.eigenvalues, 4))"""),
    ("md", """\
## Gap against contact, and Bode plots

Before the next cell computes them: inside the gap, what are the four eigenvalues of the physical plant?"""),
    ("code", """\
# Exercise 1 (answer before the next cell): the four eigenvalues of the physical plant (viscous friction)
# linearized inside the gap [1/s]
answer_gap = None
checks.check_gap_eigenvalues(answer_gap)"""),
    ("code", """\
from gtsctl.linearization.gap_contact import gap_vs_contact

cmp = gap_vs_contact("physical")
for row in cmp.rows():
    print(row["case"], np.round(row["eigenvalues"], 4), "responds:", row["responds"])
cmp.plot();"""),
    ("md", """\
The flank stiffness sets the mesh resonance. The slider recomputes the contact linearization:"""),
    ("code", """\
from gtsctl.labs.explore import StiffnessExplorer

stiff = StiffnessExplorer(stiffness=1.0)   # Table 1 has k_r = 0.3 N m/rad: exercise 2 asks for it
stiff.widget()"""),
    ("code", """\
fig, ax = plt.subplots(figsize=(6, 3))
for k in (1.0, 3.0, 10.0):
    stiff.set(stiffness=k)  # moves the slider above
    ax.loglog(*stiff.line_data("contact"), label=f"k = {k:g} N m/rad")
ax.set_xlabel("omega [rad/s]"); ax.set_ylabel("|theta_l/tau| [rad/(N m)]"); ax.legend(fontsize="small")
print(f"k = 10 N m/rad: undamped mesh frequency {stiff.info['omega_n']:.3g} rad/s")"""),
    ("md", "## Exercises (exercise 1 is above, before the cell that answers it)"),
    ("code", """\
# 2. the undamped natural frequency of the mesh in contact (Table 1, right flank) by hand [rad/s]
answer_wn = None
checks.check_contact_frequency(answer_wn)"""),
    ("md", r"""Exercise 3 is code: compute $A = \partial f/\partial x$ and $B = \partial f/\partial \tau$ of a python-control
system yourself, by finite differences of its right-hand side `sys.dynamics(t, x, u)`. Column $j$ of $A$ is
$\left(f(x_0 + h e_j, \tau_0) - f(x_0 - h e_j, \tau_0)\right) / (2h)$, with $e_j$ the $j$-th unit vector; $B$ is the same
difference in $\tau$. (`sys.linearize` does this for you; here you write it.) The check calls your function on the
physical plant at operating points in the gap and on both flanks, away from the corners where the plant is not
differentiable, and compares with the Jacobians of eq. 1 worked out by hand."""),
    ("code", """\
# Exercise 3 (complete the code): A and B of a python-control system by central differences
def jacobian(sys, x0, tau0):
    \"\"\"A = df/dx (4 x 4) and B = df/dtau (4 x 1) of x' = f(x, tau) = sys.dynamics(0, x, [tau]) at (x0, tau0).\"\"\"
    h = 1e-6
    A, B = None, None  # your code: one column of A per state (x0 moved by +-h in that state only), then B for tau
    return A, B


checks.check_jacobian_code(jacobian)"""),
    ("md", """\
## Summary

* A linearization holds near a trim; at the corners of the dead zone and at `omega_m = 0` the plant is not
  differentiable, and gtsctl gives the one-sided models instead of a wrong Jacobian.
* Inside the gap motor and load are two free bodies: the load does not respond to the motor.
* In contact the plant is a two-mass spring whose mesh frequency grows as the square root of the stiffness.
* Where the plant is differentiable, central differences of its right-hand side give A and B; at a kink they
  give the average of the two one-sided models, which is neither."""),
]

LABS["lab5_describing_functions"] = [
    ("md", """\
# Lab 5 — Describing functions and limit cycles

Close a PID loop on the load angle around the physical plant. Cut the loop at the mesh: a linear part
`q = -G(s) u` and the dead zone `u = Dead(q)`. If `q` oscillates as `B + A sin(omega t)`, the dead zone's output
has a first harmonic `N(A, B) A sin(omega t)` (the **dual-input describing function**; `B` is needed because
Table 1's gap is asymmetric). A cycle needs `1 + G(j omega) N(A, B) = 0` (harmonic balance) and a zero mean
mesh torque (dc balance); Loeb's test says whether it is stable. The prediction is an approximation: it assumes a
nearly sinusoidal `q`.

**Objectives.** After this lab you can
* compute the describing function of a dead zone;
* predict a limit cycle by harmonic balance and check it against a simulation;
* recognise where the describing function fails: stick-slip.

**Prerequisites.** Labs 1 and 4; Fourier series; Nyquist plots; PID control.

**Time.** About 60 minutes."""),
    ("code", SETUP),
    ("md", r"""## The describing function on the page

For $q = B + A \sin\psi$ the dead zone's output has a mean (its dc part) and the first harmonic
$N(A, B)\, A \sin\psi$, with

$$
N(A, B) = \frac{1}{\pi A} \int_0^{2\pi} \mathrm{Dead}(B + A \sin\psi)\, \sin\psi \; d\psi .
$$

A cycle of amplitude $A$ and frequency $\omega$ needs $1 + G(j\omega)\, N(A, B) = 0$ (harmonic balance) and
a zero mean mesh torque (dc balance)."""),
    ("code", """\
from gtsctl.limit_cycles.describing import AsymmetricDeadZoneDF, numeric_describing_function

df = AsymmetricDeadZoneDF.from_params(gtsctl.TABLE1)
A = np.linspace(0.004, 0.05, 60)
fig, ax = plt.subplots(figsize=(6, 3))
for B in (0.0, -0.0005, 0.0005):
    ax.plot(A, [df.first_harmonic_gain(a, B) for a in A], label=f"B = {B:g} rad")
ax.set_xlabel("A [rad]"); ax.set_ylabel("N(A, B) [N m/rad]"); ax.legend(fontsize="small")
N_num, mean_num = numeric_describing_function(df, 0.01, -0.0005)   # quadrature of the Fourier integrals
print(f"N(0.01, -0.0005): closed form {df.first_harmonic_gain(0.01, -0.0005):.6f}, quadrature {N_num.real:.6f} N m/rad")"""),
    ("code", """\
gains = gtsctl.PIDGains(kp=1.0, ki=0.2, kd=0.02)
sym = gtsctl.TABLE1.replace(alpha_r=0.025, alpha_l=0.025, k_r=0.3, k_l=0.3)   # symmetric gap 0.05 rad
loop = gtsctl.PIDLoop(sym, gains, r=1.0)
pred = gtsctl.predict_pid_loop(loop)
pred"""),
    ("code", """\
pred.plot();"""),
    ("code", """\
# Exercise 2 (answer before the next cell): does this loop (Kp = 1, Ki = 0.2, viscous friction) oscillate
# for ever? (True / False) The check simulates the loop itself.
answer_cycle = None
checks.check_cycle_exists(answer_cycle, loop=loop)"""),
    ("code", """\
T_FINAL = 60.0 if QUICK else 200.0
sim = gtsctl.simulate_pid_loop(loop, t_final=T_FINAL)
sim.plot()
c, s = pred.cycles[0], sim.cycle
print(f"predicted A = {c.amplitude:.4g} rad, omega = {c.omega:.4g} rad/s ({'stable' if c.stable else 'unstable'} by Loeb)")
if s is not None:
    print(f"simulated A = {s.amplitude:.4g} rad, omega = {s.omega:.4g} rad/s: errors {c.amplitude / s.amplitude - 1:+.1%} / {c.omega / s.omega - 1:+.1%}")"""),
    ("md", """\
## Where the describing function fails: stick-slip

With Stribeck friction the motor sticks for part of each period. Before you run the next cell, answer exercise 3."""),
    ("code", """\
# Exercise 3 (answer before the next cell): for which friction, 'viscous' or 'stribeck', does the
# describing function miss the cycle?
answer_fails = None
checks.check_df_fails(answer_fails)"""),
    ("md", """\
The stuck phases are long: for the first few hundred seconds the signal looks as if it had settled, and a 200 s
run would say so. Simulate 1000 s (a fraction of a second on the compiled engine):"""),
    ("code", """\
stick = gtsctl.PIDLoop(sym, gains, friction="stribeck", r=1.0)
pred_s = gtsctl.predict_pid_loop(stick)
sim_s = gtsctl.simulate_pid_loop(stick, t_final=1000.0)
sim_s.plot()
print("prediction:", pred_s.cycles[0] if pred_s.cycles else "none")
print("simulation:", sim_s.cycle if sim_s.cycle else sim_s.detection.message)"""),
    ("md", """\
## Explore the gains and the friction

Each new setting simulates the loop (`simulate_pid_loop`: 60 s with viscous friction, 1000 s with the stick-slip
frictions; a 1000 s run shows its first 100 s at once, then the whole run) and then solves the harmonic balance.
The last 16 settings are kept, and the other frictions of the current gains are computed while you look, so
going back, or switching the friction, is one picture. Try a large `Kp`: what does the title say?"""),
    ("code", """\
from gtsctl.labs.explore import PIDExplorer

pid = PIDExplorer()
pid.widget()"""),
    ("code", """\
pid.set(kp=2.0)  # moves the slider above"""),
    ("md", "## Exercises (exercises 2 and 3 are above, before the cells that answer them)"),
    ("code", """\
# 1. the describing function of a symmetric dead zone, half-width 0.025 rad, slope 0.3 N m/rad, at A = 0.1 rad
answer_N = None
checks.check_dead_zone_df(answer_N, A=0.1, delta=0.025, k=0.3)"""),
    ("md", r"""Exercise 4 is code: complete the function so that it computes the describing function of the symmetric dead zone
(half-width $\delta$, slope $k$) by quadrature of the integral above (with $B = 0$),
$N(A) = \frac{1}{\pi A}\int_0^{2\pi} \mathrm{Dead}(A \sin\psi)\,\sin\psi\,d\psi$.
The dead zone is the library's `dead_zone(q, k_r, k_l, alpha_r, alpha_l)` (eq. 2); the integral is yours.
The check calls your function at several amplitudes, inside the gap and beyond, and compares it with the
closed form of exercise 1."""),
    ("code", """\
# Exercise 4 (complete the code): N(A) of the dead zone by quadrature
from gtsctl.models.backlash import dead_zone


def describing_function(A, delta, k):
    \"\"\"N(A) [N m/rad] of the dead zone of half-width delta [rad] and slope k [N m/rad], amplitude A [rad].\"\"\"
    N = None  # your code: a grid of psi over one period, Dead(A sin psi) sin psi on it, the integral / (pi A)
    return N


checks.check_df_quadrature(describing_function)"""),
    ("md", """\
## Summary

* The dual-input describing function `N(A, B)` of the asymmetric dead zone, harmonic balance and dc balance
  predict the PID loop's limit cycle; Loeb's test tells a stable cycle from an unstable one.
* With viscous friction the prediction is close to the simulated cycle.
* With Stribeck friction the motor sticks for long phases of each period: a relaxation oscillation, far from a
  sinusoid, which the describing function misses by far; only a long enough simulation shows it."""),
]

LABS["lab6_robustness"] = [
    ("md", """\
# Lab 6 — Robustness of feedback linearization when the model is wrong

The FL law cancels the smooth model's nonlinearities exactly. The real plant has the exact dead zone, Stribeck
friction with stiction, and parameters that are not what the design assumed. This lab applies the paper's law
(designed on the smooth Table 1 model, poles at -3) to plants that differ, and looks at the claims
"complete tracking without steady-state error" and "the fewest switchings".

The sharpest effect is at standstill. In the smooth model the motor row is
$B\\,\\dot\\omega_m = \\tau - a_i \\operatorname{sign}(\\omega_m) - b_i\\, \\omega_m$ (eqs. 17-18 with erratum E6 and
erratum E8), so the law of eqs. 23-27 compensates the friction with a term $a_i \\operatorname{sign}(\\omega_m)$,
which jumps when the motor speed crosses zero. At `omega_m = 0` exactly, the convention `sign(0) = 0` decides the
torque: a **knife edge**.

**Objectives.** After this lab you can
* apply a law designed on one model to plants that differ, and read its tracking error and switch count;
* explain the knife edge of the friction compensation at `omega_m = 0`;
* judge the paper's claims with a small robustness study, and write one with `run_batch`.

**Prerequisites.** Labs 2 and 3.

**Time.** About 55 minutes."""),
    ("code", SETUP),
    ("code", """\
# Exercise 2 (answer before the next cell): on which plant does the paper's law end without steady-state
# error: 'smooth', 'hybrid4' or 'physical'?
answer_plant = None
checks.check_zero_error_plant(answer_plant)"""),
    ("code", """\
rows = {}
for plant, friction in (("smooth", "viscous"), ("hybrid4", "viscous"), ("physical", "viscous"), ("physical", "stribeck")):
    res = gtsctl.simulate(plant, friction=friction)
    rows[plant, friction] = res
    print(f"{plant:8s} {friction:8s}: r - theta_l(10 s) = {res.r - res.theta_l[-1]:+.3e} rad, "
          f"{res.switch_count:3d} switches, max |tau| = {np.max(np.abs(res.tau)):.3g} N m")"""),
    ("code", """\
fig, ax = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
for (plant, friction), res in rows.items():
    ax[0].plot(res.t, res.theta_l, label=f"{plant}/{friction}")
    ax[1].plot(res.t, res.tau)
ax[0].axhline(2.0, color="0.6", ls="--", lw=0.8); ax[0].set_ylabel("theta_l [rad]"); ax[0].legend(fontsize="small")
ax[1].set_ylabel("tau [N m]"); ax[1].set_xlabel("t [s]");"""),
    ("md", """\
## The knife edge at omega_m = 0

Evaluate the law's torque at one state with `omega_m` just below, at, and just above zero:"""),
    ("code", """\
from gtsctl.models.fl_law import fl_torque, fl_transform, outer_loop_input

pv = gtsctl.TABLE1.vector()
d = gtsctl.design_outer_loop(-3)
x_rest = rows["physical", "stribeck"].states[:, -1].copy()
for w in (-1e-9, 0.0, 1e-9):
    x = x_rest.copy(); x[3] = w
    z = fl_transform(x, pv)
    v = outer_loop_input(*z, *d.k, d.M, 2.0)
    tau, status = fl_torque(x, v, pv, np.inf)
    print(f"omega_m = {w:+.0e} rad/s: tau = {tau:+.4f} N m")
print(f"breakaway F_s = {gtsctl.TABLE1.F_s} N m")"""),
    ("md", """\
With `sign(0) = 0` the torque at rest is below breakaway: the motor stays stuck, and the load stays off the
reference. The controller option `sign_at_rest='torque'` compensates `a_i` in the direction of the commanded
torque while the motor is held:"""),
    ("code", """\
for sign in ("zero", "torque"):
    res = gtsctl.FastClosedLoop("physical", friction="stribeck", sign_at_rest=sign).simulate()
    print(f"sign_at_rest = {sign!r:8s}: r - theta_l(10 s) = {2.0 - res.theta_l[-1]:+.3e} rad, {res.switch_count} switches")"""),
    ("md", """\
The knife edge decides the outcome more than the model errors below.

## Explore: wrong inertia, wrong gap, another rho, another friction

Each new setting is simulated event-exact on the compiled engine (`gtsctl.FastClosedLoop`), so stiction and the
switch counts are exact; the last 32 settings are kept, so going back to one simulates nothing."""),
    ("code", """\
from gtsctl.labs.explore import RobustnessExplorer

robust = RobustnessExplorer()
robust.widget()"""),
    ("code", """\
robust.set(friction="stribeck", J_l_error=20.0)  # moves the controls above
print(robust.info)"""),
    ("md", """\
## A small study

A few points of a robustness study (`gtsctl robustness` at the shell sweeps these errors systematically):"""),
    ("code", """\
errors = (-20.0, 20.0) if QUICK else (-20.0, -10.0, 0.0, 10.0, 20.0)
fig, ax = plt.subplots(1, 2, sharey=True, figsize=(8, 3))
print("J_l error  plant/friction     r - theta_l(10 s)  switches")
for e in errors:
    for a, (plant, friction) in zip(ax, (("hybrid4", "viscous"), ("physical", "stribeck"))):
        robust.set(plant=plant, friction=friction, J_l_error=e, gap_error=0.0)  # moves the controls above
        print(f"{e:+6.0f} %   {plant:8s}/{friction:8s}  {robust.info['error']:+.3e} rad   {robust.info['switch_count']}")
        a.plot(*robust.line_data("theta_l"), lw=0.9, label=f"J_l {e:+.0f} %")
        a.set_title(f"{plant}/{friction}", fontsize="medium"); a.set_xlabel("t [s]")
ax[0].set_ylabel("theta_l [rad]"); ax[0].legend(fontsize="small");"""),
    ("md", "## Exercises (exercise 2 is at the top, before the cell that answers it)"),
    ("code", """\
# 1. a gearbox whose line d1 has a1 = 1.2 N m (Table 1 otherwise): by how much does the FL torque jump when
#    omega_m crosses zero (|omega_m| < v_sw)? [N m]
answer_jump = None
checks.check_compensation_jump(answer_jump, params=gtsctl.TABLE1.replace(a1=1.2))"""),
    ("md", """\
Exercise 3 is code: a robustness sweep of your own. `gtsctl.run_batch(loop, params=plants)` simulates one loop on
many plants in one compiled call; the loop's law stays what it was designed on (Table 1: the plants vary, the
controller does not), and each run starts from the paper's `x0` with `r = 2` rad for 10 s. Its result has
`theta_l` (one row per run), `r` and `final_error` (`theta_l` at the end minus `r`). The check runs each plant
itself, one simulation at a time, and compares."""),
    ("code", """\
# Exercise 3 (complete the code): a robustness sweep over the load inertia J_l with run_batch
def sweep_J_l(errors):
    \"\"\"r - theta_l(10 s) [rad] of the paper's loop on the physical plant with Stribeck friction, for each error
    of J_l in ``errors`` [%] (J_l = (1 + error/100) J_l of Table 1); all runs in one run_batch call.\"\"\"
    loop = gtsctl.FastClosedLoop("physical", friction="stribeck")  # the law: designed on Table 1, poles -3
    final = None  # your code: one plant per error, one gtsctl.run_batch call, r - theta_l at the end of each run
    return final


checks.check_sweep_code(sweep_J_l)"""),
    ("md", """\
## Summary

* The FL law designed on the smooth model makes that model an exact linear chain; on the plants that differ
  (exact dead zone, impacts, Stribeck friction, wrong parameters) the loop is no longer linear.
* The friction compensation `a_i sign(omega_m)` jumps where the motor comes to rest: the convention for
  `sign(0)` decides whether a stuck motor breaks away, more than the model errors do.
* Claims like "complete tracking" and "fewest switchings" hold for the model the law was designed on; a
  robustness study is how to check them on others; `run_batch` runs one loop on many plants in one call."""),
]

LABS["lab7_identification"] = [
    ("md", """\
# Lab 7 — From a measured record to a design: identify the gearbox, then control it

Every lab so far started from Table 1. A real gearbox comes without its parameters: the motor's data sheet gives
`J_m`, the gears' give `k_g`, but the load inertia, the gap and the friction levels are whatever the machine has.
This lab takes the path an engineer takes with a new rig: **plan** an experiment, **measure**, **fit** the
grey-box model to the record, **read** how well the record determines each parameter, **redesign** the FL law on
the fitted plant and **check** the design on the rig, and on every plant the record cannot rule out.

The rig is synthetic: it draws its parameters from a seeded generator and does not print them (your instructor
may give you another seed). Unknown are `J_l`, `alpha_r`, `alpha_l`, `F_c` and `F_s`; the others are Table 1's.

**Objectives.** After this lab you can
* plan an excitation that makes the gap and the friction show in a record, and say why a weak one shows nothing;
* fit a grey-box model to a record with `gtsctl.identify.fit_record` and read its estimates, standard errors and
  95 % intervals;
* redesign the FL law on the fitted plant, with the friction lines of the fitted curve;
* check a design on the true plant and on the plants the record cannot rule out, with `run_batch`.

**Prerequisites.** Labs 1, 2 and 6; least squares; confidence intervals.

**Time.** About 60 minutes."""),
    ("md", r"""## The model on the page

The rig is the physical plant, eq. 1, with the dead zone of eq. 2 and Stribeck friction on the motor (eq. 3,
erratum E1), $q = \theta_m - k_g \theta_l$:

$$
J_l\,\dot\omega_l = k_g\,\mathrm{Dead}(q) - c_l\,\omega_l, \qquad J_m\,\dot\omega_m = \tau - \mathrm{Dead}(q) - F(\omega_m),
\qquad F(v) = \left(F_c + (F_s - F_c)\,e^{-|v|/v_s}\right)\operatorname{sign}(v) + F_v\,v \quad (v \ne 0),
$$

and at $v = 0$ the motor is stuck while $|\tau - \mathrm{Dead}(q)| \le F_s$.

A record is the torque $\tau(t_k)$ and the encoder angles $\theta_l(t_k)$, $\theta_m(t_k)$ at the samples $t_k$. The fit
drives the model with the recorded torque (open loop, event-exact) and chooses the free parameters $p$ that
minimise the weighted residual, each signal $s$ weighted by its own noise level:

$$
S(p) = \sum_{s \in \{\theta_l,\, \theta_m\}} \sum_k w_s^2 \left(y_s(t_k) - \hat y_s(t_k; p)\right)^2 .
$$

With $J$ the Jacobian of the weighted residuals at the optimum $\hat p$, $N$ residuals and $P$ free parameters, the
covariance of the estimates and the 95 % interval of parameter $i$ are

$$
\operatorname{Cov}(\hat p) \approx s^2 \left(J^T J\right)^{-1}, \quad s^2 = \frac{S(\hat p)}{N - P}, \qquad
\hat p_i \pm t_{0.975,\,N-P} \sqrt{\operatorname{Cov}_{ii}} .
$$

Before measuring, the same formula at the nominal parameters, with the encoders' quantization noise
(one count over $\sqrt{12}$), gives the intervals that a planned input promises."""),
    ("code", SETUP),
    ("code", """\
from gtsctl.identify import excitation, expected_intervals, fit_record
from gtsctl.labs.rig import RANGES, Rig

FREE = tuple(RANGES)   # what the rig does not tell: J_l, alpha_r, alpha_l, F_c, F_s
rig = Rig(seed=7)      # your instructor may give you another seed
rig"""),
    ("md", """\
## Plan the experiment

A record teaches the fit only what the parameters did during it. So the excitation must make them act: the motor
must break free (stiction holds it up to `F_s`), `q` must cross the gap to both flanks (a flank that is never
reached leaves its `alpha` unseen), and the motor's speed should span both sides of `v_sw`.
`gtsctl.identify.excitation` writes three kinds of torque, sampled at 1 kHz: a chirp, a PRBS (random +-`tau_max`)
and steps. Answer exercise 1 before you move the explorer below."""),
    ("code", """\
# Exercise 1 (answer before you use the explorer below): does a 2 s chirp of 1 N m move the motor of a
# Table 1 rig from rest? (True / False)
answer_moves = None
checks.check_planned_motion(answer_moves, tau_max=1.0)"""),
    ("md", """\
The explorer simulates a plan on the nominal rig (Table 1, your guess before measuring), 2 s from rest, and shows
`q` against the gap and `omega_m` against `v_sw`:"""),
    ("code", """\
from gtsctl.labs.explore import PlanExplorer

plan = PlanExplorer()
plan.widget()"""),
    ("code", """\
plan.set(kind="steps", tau_max=2.0)  # moves the controls above"""),
    ("md", """\
What each plan promises: the 95 % half-width to expect for each free parameter, relative to its nominal value
(Table 1 as the guess, 16-bit encoders), for the three kinds at 3 N m:"""),
    ("code", """\
for kind in ("chirp", "prbs", "steps"):
    promised = expected_intervals(*excitation(kind, t_final=2.0, tau_max=3.0), free=FREE)
    print(f"{kind:6s}", "  ".join(f"{name} {v['relative']:.1e}" for name, v in promised.items()))"""),
    ("md", """\
The gap is the least certain parameter: every kind promises it to under a percent, and every other parameter at
least fifty times better, because only the instants of contact, a few per reversal, carry the gap. Take the chirp,
gtsctl's default: it reverses the motor every half period and sweeps its speed.

## Measure and fit

The rig's record: the torque its drive applied (the command plus the drive's ripple, which the torque sensor
records) and the two encoder angles. The fit starts from Table 1 and takes a few seconds:"""),
    ("code", """\
t, tau = excitation("chirp", t_final=2.0, tau_max=3.0)
record = rig.measure(t, tau)
fit = fit_record(record, free=FREE)   # least squares on the event-exact engine
fit"""),
    ("code", """\
fig, ax = plt.subplots(4, 1, sharex=True, figsize=(7, 7))
fit.plot(ax=ax);   # data and fit, then the residual, of each angle"""),
    ("md", """\
## Read the intervals

The table gives each free parameter's estimate, standard error and 95 % interval, in the parameter's unit; the
notes below it name what the record determines only in combination, or not at all."""),
    ("code", """\
# Exercise 2: which free parameter has the widest 95 % interval relative to its estimate? (a name, e.g. 'J_l')
answer_widest = None
checks.check_widest_interval(answer_widest, fit)"""),
    ("code", """\
# Exercise 3: is Table 1's alpha_l (0.002 rad) inside the fit's 95 % interval of alpha_l? (True / False)
answer_inside = None
checks.check_table1_in_interval(answer_inside, fit, "alpha_l")"""),
    ("md", """\
The residuals are at the level of the encoders' quantization (one count, 9.6e-5 rad, over the square root of 12):
the model is the rig's own, so only the sensors' noise is left, and the intervals are narrow. On a real gearbox a model error (another friction law, a compliant shaft) shows as a
residual well above that level, and the intervals then say less than they seem to. A strong correlation (the
notes) means the record moves two parameters together: here the Coulomb and static levels, which both act while
the motor slides slowly.

## Redesign the FL law on the fitted plant"""),
    ("md", r"""The FL law (lab 2) is designed on the smooth model, whose friction is the two lines of eqs. 4-7. The fit moved
the Stribeck curve, so draw the lines again from the fitted curve: $d_1$ is the tangent at $0^+$ and $d_2$ the
tangent at $v_2 = 10\,v_s$, as Table 1's lines are (erratum E2):

$$
a_1 = F(0^+) = F_s, \quad b_1 = F'(0^+) = F_v - \frac{F_s - F_c}{v_s}, \qquad
b_2 = F'(v_2), \quad a_2 = F(v_2) - b_2\, v_2 .
$$

`gtsctl.params.two_line_from_stribeck(F_c, F_s, F_v, v_s, v_max)` draws them. Everything else of the design
model is the fit's."""),
    ("code", """\
# Exercise 4 (complete the code): the parameters to design the FL law on, from the fit
from gtsctl.params import two_line_from_stribeck


def design_from_fit(fit):
    \"\"\"fit.params (each field fitted or fixed) with the friction lines a1, b1, a2, b2 of the fitted Stribeck curve.\"\"\"
    p = fit.params
    design = None  # your code: the tangents of p's curve (d2 at v_max = 10 v_s), then p.replace(a1=..., ...)
    return design


checks.check_design_code(design_from_fit, fit)"""),
    ("md", """\
## Check it on the rig

`rig.run_batch(loop)` runs a loop on the rig (its true parameters, which it does not print): the law is designed
on `loop.design_params`, the plant is the rig. Lab 6 showed that the law's `sign(0)` at rest decides more than any
parameter error; the comparison below takes `sign_at_rest='torque'`, and shows `'zero'` as well. Answer exercise 5
first."""),
    ("code", """\
# Exercise 5 (answer before the next cell): with sign_at_rest='torque', which design ends closer to r on the
# rig: the law designed on Table 1 or on the fit? ('table1' or 'fitted')
answer_closer = None
checks.check_better_design(answer_closer, rig, fit)"""),
    ("code", """\
design = design_from_fit(fit)
if design is None:   # exercise 4 not done yet: the fitted parameters with Table 1's friction lines
    design = fit.params
fig, ax = plt.subplots(figsize=(7, 3))
print("designed on  sign(0)  r - theta_l(10 s)  switches")
for sign in ("zero", "torque"):
    for name, d in (("Table 1", gtsctl.TABLE1), ("the fit", design)):
        loop = gtsctl.FastClosedLoop("physical", friction="stribeck", design_params=d, sign_at_rest=sign)
        res = rig.run_batch(loop)
        print(f"{name:11s}  {sign:7s}  {res.r[0] - res.theta_l[0, -1]:+.3e} rad  {res.switch_count[0]:4d}")
        if sign == "torque":
            ax.plot(res.t, res.theta_l[0], label=f"designed on {name}")
ax.axhline(2.0, color="0.6", ls="--", lw=0.8)
ax.set_xlabel("t [s]"); ax.set_ylabel("theta_l [rad]"); ax.legend(fontsize="small");"""),
    ("md", """\
## Robustness: every plant the record cannot rule out

One rig is one plant. Before the measurement, the rig could have been any plant of the ranges its parameters
were drawn from; after it, any plant inside the fit's 95 % box. `sample_params` draws plants uniformly from such a
box, and `run_batch` runs one loop on all of them in one compiled call (the law fixed, the plants varying).
(Until exercise 4 is done, the "fitted design" keeps Table 1's friction lines: the second row then shows what
the lines alone cost.)"""),
    ("code", """\
from gtsctl.simulation.batch import sample_params

rng = np.random.default_rng(1)
n = 10 if QUICK else 40
box = {name: (lo, hi) for name, lo, hi in zip(fit.free, fit.ci_low, fit.ci_high)}
studies = {"before: Table 1 design, the ranges": (sample_params(gtsctl.TABLE1, n, rng, **RANGES), gtsctl.TABLE1),
           "after: fitted design, the 95 % box": (sample_params(fit.params, n, rng, **box), design)}
fig, ax = plt.subplots(figsize=(7, 3))
for label, (plants, d) in studies.items():
    loop = gtsctl.FastClosedLoop("physical", friction="stribeck", design_params=d, sign_at_rest="torque")
    batch = gtsctl.run_batch(loop, params=plants, on_error="record")
    err = np.abs(batch.final_error[batch.ok])
    print(f"{label}: {int(batch.ok.sum())} of {n} runs, |r - theta_l(10 s)| median {np.median(err):.2e} rad, "
          f"worst {np.max(err):.2e} rad")
    ax.hist(np.log10(err), bins=12, alpha=0.6, label=label)
ax.set_xlabel("log10 |r - theta_l(10 s)| [rad]"); ax.set_ylabel("plants"); ax.legend(fontsize="small");"""),
    ("md", """\
## Summary

* A record determines only what acted during it: an excitation below the breakaway torque shows nothing, one that
  never reaches a flank leaves its gap unseen. `expected_intervals` says before measuring what a plan promises.
* The grey-box fit (`fit_record`) simulates the model event-exact under the recorded torque; its intervals come
  from the Jacobian at the optimum and the residual variance, and its notes name what the record does not
  determine. The gap is the hardest parameter: only the instants of contact carry it.
* The FL law designed on the fitted plant, with the friction lines of the fitted curve, ends within a milliradian
  of r on the rig (with `sign_at_rest='torque'`); the law designed on Table 1 misses by ten times that or more.
* A robustness check runs the design on every plant the record cannot rule out (`sample_params`, `run_batch`),
  not only on the estimate."""),
]


# The instructor's answers: each replaces the line ``answer_... = None`` of an exercise cell.
# They are worked by hand, to 3 significant figures where the answer is a number, as a student
# would write them; the suite executes the set and every check must answer "right"
# (tests/test_labs_notebooks.py), so the key cannot drift from the checks.
SOLUTIONS: dict[str, dict[str, str]] = {
    "lab1_backlash_friction": {
        "answer_dead = None": "answer_dead = 0.003  # right flank: k_r (q - alpha_r) = 0.3 * (0.011 - 0.001)",
        "answer_kink = None": "answer_kink = 2.99e-4  # (ln 2 - ln(1 + exp(-rho k_l (alpha_r + alpha_l))))/rho"
                              ", rho k_l (alpha_r + alpha_l) = 0.012",
        "answer_v_sw = None": "answer_v_sw = 0.432  # (a1 - a2)/(b2 - b1) = 0.7/1.62",
        "answer_breakaway = None": "answer_breakaway = 1.8  # stuck while |tau| <= F_s (eq. 3, erratum E1); "
                                   "a1 belongs to the lines",
        "    dx = None  # your code: q, the mesh torque T = Dead(q) (eq. 2), then the four rows of eq. 1":
            "    p = params\n"
            "    q = theta_m - p['k_g'] * theta_l\n"
            "    T = dead_zone(q, p['k_r'], p['k_l'], p['alpha_r'], p['alpha_l'])  # eq. 2\n"
            "    dx = [omega_l, (p['k_g'] * T - p['c_l'] * omega_l) / p['J_l'],\n"
            "          omega_m, (tau - T - p['c_m'] * omega_m) / p['J_m']]",
        "gearbox = None  # your code: ct.nlsys of gearbox_update: states 'theta_l', 'omega_l', 'theta_m', 'omega_m', "
        "input 'tau', params=p.to_dict()":
            "gearbox = ct.nlsys(gearbox_update, None, name='my_gearbox', inputs=['tau'],\n"
            "                   states=['theta_l', 'omega_l', 'theta_m', 'omega_m'], params=p.to_dict())",
    },
    "lab2_fl_design": {
        "answer_degree = None": "answer_degree = 4  # tau -> omega_m -> theta_m -> Ts(q) in omega_l' -> theta_l",
        "answer_k, answer_M = None, None": "answer_k, answer_M = [24, 50, 35, 10], 24  "
                                           "# (s+1)(s+2)(s+3)(s+4) = s^4 + 10 s^3 + 35 s^2 + 50 s + 24",
        "answer_place = None": "answer_place = False  # place_poles: a pole at most rank(B) = 1 times",
        "answer_ratio = None": "answer_ratio = 0.5  # the response is a function of p t",
        "    k, M = None, None  # your code":
            "    c = np.poly(poles).real  # s^4 + c3 s^3 + c2 s^2 + c1 s + c0, highest power first\n"
            "    k, M = c[:0:-1], c[-1]  # k = [c0, c1, c2, c3]; M = c0 makes z1 = r at rest",
    },
    "lab3_hybrid_switching": {
        "answer_impact = None": "answer_impact = 1.00  # (J_m w_m + J_l w_l/k_g)/(J_m + J_l/k_g^2) "
                                "= (0.02 + 0.01)/0.03",
        "answer_exact = None": "answer_exact = 'events'",
        "    x_plus = None  # your code: the angles stay; the speeds from the momentum and the common motion after it":
            "    p = params\n"
            "    w_m = (p.J_m * omega_m + p.J_l * omega_l / p.k_g) / (p.J_m + p.J_l / p.k_g**2)  # momentum, motor side\n"
            "    x_plus = (theta_l, w_m / p.k_g, theta_m, w_m)  # the teeth move together: omega_m = k_g omega_l",
    },
    "lab4_linearization": {
        "answer_gap = None": "answer_gap = [0.0, -0.24, 0.0, -10.0]  # 0, -c_l/J_l, 0, -c_m/J_m",
        "answer_wn = None": "answer_wn = 6.71  # sqrt(k_r (1/J_m + k_g^2/J_l)) = sqrt(0.3 * 150)",
        "    A, B = None, None  # your code: one column of A per state (x0 moved by +-h in that state only), then B for tau":
            "    f = lambda x, tau: np.asarray(sys.dynamics(0.0, x, [tau]))\n"
            "    E = np.eye(4)\n"
            "    A = np.column_stack([(f(x0 + h * E[j], tau0) - f(x0 - h * E[j], tau0)) / (2 * h) for j in range(4)])\n"
            "    B = ((f(x0, tau0 + h) - f(x0, tau0 - h)) / (2 * h)).reshape(4, 1)",
    },
    "lab5_describing_functions": {
        "answer_N = None": "answer_N = 0.206  # k (1 - (2/pi)(asin(d) + d sqrt(1 - d^2))), d = delta/A = 0.25",
        "answer_cycle = None": "answer_cycle = True  # the DF predicts a stable cycle, the simulation keeps it",
        "answer_fails = None": "answer_fails = 'stribeck'  # stick-slip is far from a sinusoid",
        "    N = None  # your code: a grid of psi over one period, Dead(A sin psi) sin psi on it, the integral / (pi A)":
            "    psi = np.linspace(0.0, 2.0 * np.pi, 2000, endpoint=False)  # one period, evenly\n"
            "    # the integral over one period is 2 pi times the mean over an even grid\n"
            "    N = 2.0 * np.mean(dead_zone(A * np.sin(psi), k, k, delta, delta) * np.sin(psi)) / A",
    },
    "lab6_robustness": {
        "answer_jump = None": "answer_jump = 2.4  # a1 sign(omega_m) jumps by 2 a1",
        "answer_plant = None": "answer_plant = 'smooth'  # the model the law was designed on",
        "    final = None  # your code: one plant per error, one gtsctl.run_batch call, r - theta_l at the end of each run":
            "    plants = [gtsctl.TABLE1.replace(J_l=gtsctl.TABLE1.J_l * (1 + e / 100)) for e in errors]\n"
            "    batch = gtsctl.run_batch(loop, params=plants)  # the plants vary, the law does not\n"
            "    final = batch.r - batch.theta_l[:, -1]",
    },
    "lab7_identification": {
        "answer_moves = None": "answer_moves = False  # in the gap only tau and friction act: stuck while |tau| <= F_s = 1.5",
        "answer_widest = None": "answer_widest = FREE[int(np.argmax((fit.ci_high - fit.ci_low) / 2 / np.abs(fit.estimate)))]"
                                "  # half-width / estimate, read off the table",
        "answer_inside = None": "answer_inside = bool(fit.ci_low[2] <= 0.002 <= fit.ci_high[2])  # alpha_l, the third row",
        "    design = None  # your code: the tangents of p's curve (d2 at v_max = 10 v_s), then p.replace(a1=..., ...)":
            "    lines = two_line_from_stribeck(p.F_c, p.F_s, p.F_v, p.v_s, v_max=10 * p.v_s)\n"
            "    design = p.replace(a1=lines.a1, b1=lines.b1, a2=lines.a2, b2=lines.b2)",
        "answer_closer = None": "answer_closer = 'fitted'  # the law's model is then the rig's own, up to the intervals",
    },
}

_ERRATUM = re.compile(r"(?<!\[)\b(errata?|erratum) (E\d+)\b(?!\])")


def _link_errata(markdown: str) -> str:
    """'erratum E1' in a markdown cell -> a link to docs/errata.md (a student finds the entry)."""
    return _ERRATUM.sub(lambda m: f"[{m.group(1)} {m.group(2)}](../docs/errata.md)", markdown)


def notebook(cells: list[tuple[str, str]], solutions: dict[str, str] | None = None) -> nbformat.NotebookNode:
    """The notebook of one lab; with ``solutions`` ({placeholder line: answer line}) the instructor's copy."""
    nb = nbformat.v4.new_notebook()
    nb.metadata = {"kernelspec": {"display_name": "Python 3", "language": "python", "name": "python3"},
                   "language_info": {"name": "python"}}
    unused = dict(solutions or {})
    for i, (kind, src) in enumerate(cells):
        if kind == "md":
            cell = nbformat.v4.new_markdown_cell(_link_errata(src))
        else:
            for placeholder in list(unused):
                if placeholder in src.splitlines():
                    src = src.replace(placeholder, unused.pop(placeholder))
            cell = nbformat.v4.new_code_cell(src)
        cell["id"] = f"c{i:02d}"
        nb.cells.append(cell)
    if unused:
        raise ValueError(f"answers for exercises the lab does not have: {sorted(unused)}")
    return nb


def write(folder: Path = HERE, solutions: bool = False) -> list[Path]:
    """Write every lab to ``folder`` (the instructor's set with ``solutions``); returns the paths."""
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, cells in LABS.items():
        path = folder / f"{name}.ipynb"
        nbformat.write(notebook(cells, SOLUTIONS[name] if solutions else None), path)
        paths.append(path)
    return paths


def main(argv: list[str] | None = None) -> int:
    import argparse

    parser = argparse.ArgumentParser(description="Write the lab notebooks (without outputs).")
    parser.add_argument("folder", nargs="?", type=Path, default=HERE,
                        help="where to write the student set (default: notebooks/)")
    parser.add_argument("--solutions", metavar="DIR", type=Path,
                        help="write the instructor's set, every answer filled in, to DIR instead")
    args = parser.parse_args(argv)
    if args.solutions is not None and args.solutions.resolve() == HERE:
        parser.error("--solutions DIR must not be notebooks/ (the student set)")
    for path in write(args.solutions, solutions=True) if args.solutions is not None else write(args.folder):
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
