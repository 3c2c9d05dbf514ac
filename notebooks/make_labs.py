"""Write the six lab notebooks (without outputs) from the cell lists below.

The labs are edited here and regenerated with ``python notebooks/make_labs.py``, so that a
review sees plain Python and Markdown; ``tests/test_labs_notebooks.py`` checks that the
committed ``.ipynb`` files are what this script writes and that they carry no outputs.
"""

from __future__ import annotations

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
QUICK = quick()  # GTSCTL_LAB_QUICK=1 (set by the test suite) shortens the long runs"""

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

You will compare the models, see what `rho` does, and find where the lines meet."""),
    ("code", SETUP),
    ("code", """\
p = gtsctl.TABLE1
p"""),
    ("md", """\
## The dead zone and its smooth approximation

`gtsctl.models.backlash` has both functions. Plot them over a few gap widths."""),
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
backlash.update(rho=200.0, gap=3.0)  # what the slider does, here fixed so that the page shows it
backlash.fig"""),
    ("md", """\
## Stribeck friction and its two lines

`gtsctl.params.two_line_from_stribeck` draws the two tangents of eq. 4-5: `d1` at `v = 0+`, `d2` at a high speed.
With the Stribeck parameters that gtsctl chose for Table 1 (erratum E2), they are the paper's lines."""),
    ("code", """\
friction = FrictionExplorer()
friction.widget()"""),
    ("code", """\
print("Table 1 lines: a1 = %.4g, b1 = %.4g, a2 = %.4g, b2 = %.4g" % (p.a1, p.b1, p.a2, p.b2))
print("fitted lines:  a1 = %(a1).4g, b1 = %(b1).4g, a2 = %(a2).4g, b2 = %(b2).4g, v_sw = %(v_sw).4g rad/s" % friction.info)
friction.fig"""),
    ("md", """\
## Stiction

At rest the friction holds any applied torque up to the breakaway level (erratum E1 corrects the paper's condition).
`gtsctl.models.friction.stribeck_friction(v, applied, ...)` returns the friction torque given the speed and the
applied torque. Sweep the applied torque at rest:"""),
    ("code", """\
from gtsctl.models.friction import stribeck_friction

applied = np.linspace(0.0, 2.5, 251)
held = np.array([stribeck_friction(0.0, a, p.F_c, p.F_s, p.F_v, p.v_s) for a in applied])
fig, ax = plt.subplots(figsize=(5, 3))
ax.plot(applied, held); ax.plot(applied, applied, "k:", lw=0.8)
ax.set_xlabel("applied torque at rest [N m]"); ax.set_ylabel("friction at v = 0 [N m]")
moving = applied[np.abs(held - applied) > 1e-9]
print(f"the friction stops matching the applied torque at {moving[0]:.3g} N m")"""),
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
# 3. the switching speed where d1 and d2 meet [rad/s]
answer_v_sw = None
checks.check_switching_speed(answer_v_sw)"""),
    ("code", """\
# 4. the smallest constant torque that starts the motor from rest, teeth apart [N m]
answer_breakaway = None
checks.check_breakaway_torque(answer_breakaway)"""),
]

LABS["lab2_fl_design"] = [
    ("md", """\
# Lab 2 — Feedback linearization and pole placement

The smooth model (eqs. 13-18) is `x' = f(x) + g(x) tau` with the output `y = theta_l = x1`. Differentiate `y`
until `tau` appears: the number of derivatives is the **relative degree**. If it equals the order (4), the
coordinates `z = (y, y', y'', y''')` turn the plant into a chain of four integrators `z1'''' = v` (eq. 28), and
the law `tau = (v - Lf^4 h)/(Lg Lf^3 h)` (eqs. 23-27) makes it exact. The outer loop `v = -k z + M r` (eq. 29)
then places the four poles of the chain (eqs. 30-31)."""),
    ("code", SETUP),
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

python-control's `place` uses scipy's `place_poles`, which cannot put one pole more than `rank(B)` times:"""),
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
`gtsctl.FastClosedLoop` on every change (`benchmarks/lab_latency.py` times it)."""),
    ("code", """\
from gtsctl.labs.explore import PoleExplorer

poles = PoleExplorer()
poles.widget()"""),
    ("code", """\
rows = []
for pole in (1.5, 3.0, 6.0):
    poles.update(pole=pole)
    rows.append((pole, poles.info["settling_time"], poles.info["peak_torque"]))
    print(f"poles at -{pole:g}: settling {poles.info['settling_time']:.2f} s, max |tau| {poles.info['peak_torque']:.3g} N m")
poles.fig"""),
    ("md", """\
Faster poles settle sooner and ask for more torque (the paper's scenario starts with the motor 10 rad ahead, so
the torque peak is at the start). The linear chain alone shows the time scaling:"""),
    ("code", """\
fig, ax = plt.subplots(figsize=(6, 3))
for pole in (1.5, 3.0, 6.0):
    gtsctl.design_outer_loop(-pole).plot(ax=ax, t_final=8.0)
ax.set_title("outer loop step responses");"""),
    ("md", "## Exercises"),
    ("code", """\
# 1. the relative degree of the smooth model from tau to theta_l
answer_degree = None
checks.check_relative_degree(answer_degree)"""),
    ("code", """\
# 2. k = [k1, k2, k3, k4] and M for poles -1, -2, -3, -4, by hand (not with design_outer_loop)
answer_k, answer_M = None, None
checks.check_gains(answer_k, answer_M, poles=[-1, -2, -3, -4])"""),
    ("code", """\
# 3. does ct.place accept four poles at -3 for this single-input chain? (True / False)
answer_place = None
checks.check_place_repeated(answer_place)"""),
    ("code", """\
# 4. settling time of the chain with poles at -6 divided by that with poles at -3
answer_ratio = None
checks.check_settling_ratio(answer_ratio)"""),
]

LABS["lab3_hybrid_switching"] = [
    ("md", """\
# Lab 3 — Hybrid and smooth models, and counting switches

The four-rule model `hybrid4` (eqs. 8-11) has discrete **modes**: teeth apart or in contact, and the friction line
`d1` or `d2`. A mode changes when a **guard** crosses zero (the gap closes, `|omega_m|` passes `v_sw`). When the
teeth meet, the model has a plastic **impact**: the motor and the load take a common speed. The smooth model
(eqs. 13-18) has only the two friction lines: the paper's argument for "fewest switchings".

How many switches a run has depends on *how you simulate it*: an event-driven simulator finds every crossing by
root finding; a fixed-step or sampled simulation only sees sign changes between its samples."""),
    ("code", SETUP),
    ("code", """\
h4 = gtsctl.simulate("hybrid4")            # event-driven by default (method='events')
sm = gtsctl.simulate("smooth")
h4"""),
    ("code", """\
fig, ax = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
ax[0].plot(h4.t, h4.theta_l, label=f"hybrid4: {h4.mode_switches()} switches")
ax[0].plot(sm.t, sm.theta_l, "--", label=f"smooth: {sm.mode_switches()} switches")
ax[0].set_ylabel("theta_l [rad]"); ax[0].legend()
ax[1].step(h4.t, h4.mode, where="post"); ax[1].set_ylabel("hybrid4 mode code"); ax[1].set_xlabel("t [s]");"""),
    ("md", """\
## The impact

The event engine's own record lists the guard crossings, among them the instants where the gap closes (and the
impact resets the speeds):"""),
    ("code", """\
from gtsctl.simulation.events import simulate_events, fl_feedback

law = fl_feedback(gtsctl.TABLE1, -3.0, 2.0)
ev = simulate_events("hybrid4", law, (2.0, 0.5, 10.0, 1.0), 10.0, gtsctl.TABLE1)
for e in ev.events:
    print(f"t = {e.t:.6f} s: {e.guard}")
print("gap closings:", sum("gap closes" in e.guard for e in ev.events))"""),
    ("md", """\
## Events against a fixed step

The same loop integrated without events (the python-control system with `method='ivp'`, sampled on a grid):
the solver steps over the second contact, and the switch count is read off the samples. Watch the count change
with the grid:"""),
    ("code", """\
for points in ((101, 1001) if QUICK else (101, 1001, 10001)):
    plain = gtsctl.simulate("hybrid4", method="ivp", points=points)
    print(f"ivp, {points:6d} samples: {plain.mode_switches()} switches counted, theta_l(10 s) = {plain.theta_l[-1]:.4f} rad")
print(f"events:               {h4.mode_switches()} switches,         theta_l(10 s) = {h4.theta_l[-1]:.4f} rad")"""),
    ("md", """\
## Explore the gap

The slider re-simulates both models, event-exact on the compiled engine (`gtsctl.FastClosedLoop`), for a
factor on the gap `alpha_r, alpha_l`."""),
    ("code", """\
from gtsctl.labs.explore import GapExplorer

gap = GapExplorer()
gap.widget()"""),
    ("code", """\
gap.update(gap=3.0)
gap.fig"""),
    ("md", "## Exercises"),
    ("code", """\
# 1. the motor speed right after a plastic impact with omega_l = 0.1 rad/s, omega_m = 2 rad/s before it [rad/s]
answer_impact = None
checks.check_impact_speed(answer_impact, omega_l=0.1, omega_m=2.0)"""),
    ("code", """\
# 2. whose switch count does not depend on the output grid: 'events' or 'fixed'?
answer_exact = None
checks.check_exact_switch_count(answer_exact)"""),
]

LABS["lab4_linearization"] = [
    ("md", """\
# Lab 4 — Linearization at operating points

A linear model holds near an operating point. For the GTS the interesting points are **trims** (equilibria, or a
steady rotation), and the trouble spots are the **kinks**: the corners of the dead zone and `omega_m = 0`, where
friction jumps. There gtsctl does not pretend: it says the plant is not differentiable and gives the one-sided
models. Inside the gap the load does not respond to the motor at all; in contact the plant is a two-mass spring."""),
    ("code", SETUP),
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
## Gap against contact, and Bode plots"""),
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

stiff = StiffnessExplorer()
stiff.widget()"""),
    ("code", """\
stiff.update(stiffness=10.0)
print(f"undamped mesh frequency: {stiff.info['omega_n']:.3g} rad/s")
stiff.fig"""),
    ("md", "## Exercises"),
    ("code", """\
# 1. the four eigenvalues of the physical plant (viscous friction) linearized inside the gap [1/s]
answer_gap = None
checks.check_gap_eigenvalues(answer_gap)"""),
    ("code", """\
# 2. the undamped natural frequency of the mesh in contact (Table 1, right flank) by hand [rad/s]
answer_wn = None
checks.check_contact_frequency(answer_wn)"""),
]

LABS["lab5_describing_functions"] = [
    ("md", """\
# Lab 5 — Describing functions and limit cycles

Close a PID loop on the load angle around the physical plant. Cut the loop at the mesh: a linear part
`q = -G(s) u` and the dead zone `u = Dead(q)`. If `q` oscillates as `B + A sin(omega t)`, the dead zone's output
has a first harmonic `N(A, B) A sin(omega t)` (the **dual-input describing function**; `B` is needed because
Table 1's gap is asymmetric). A cycle needs `1 + G(j omega) N(A, B) = 0` (harmonic balance) and a zero mean
mesh torque (dc balance); Loeb's test says whether it is stable. The prediction is an approximation: it assumes a
nearly sinusoidal `q`."""),
    ("code", SETUP),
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
T_FINAL = 60.0 if QUICK else 200.0
sim = gtsctl.simulate_pid_loop(loop, t_final=T_FINAL)
sim.plot()
c, s = pred.cycles[0], sim.cycle
print(f"predicted A = {c.amplitude:.4g} rad, omega = {c.omega:.4g} rad/s ({'stable' if c.stable else 'unstable'} by Loeb)")
if s is not None:
    print(f"simulated A = {s.amplitude:.4g} rad, omega = {s.omega:.4g} rad/s: errors {c.amplitude / s.amplitude - 1:+.1%} / {c.omega / s.omega - 1:+.1%}")"""),
    ("md", """\
## Where the describing function fails: stick-slip

With Stribeck friction the motor sticks for part of each period. The oscillation is no longer a sinusoid:"""),
    ("code", """\
stick = gtsctl.PIDLoop(sym, gains, friction="stribeck", r=1.0)
pred_s = gtsctl.predict_pid_loop(stick)
sim_s = gtsctl.simulate_pid_loop(stick, t_final=T_FINAL)
sim_s.plot()
print("prediction:", pred_s.cycles[0] if pred_s.cycles else "none")
print("simulation:", sim_s.cycle if sim_s.cycle else sim_s.detection.message)"""),
    ("md", """\
## Explore the gains and the friction

Each change re-simulates the loop (`simulate_pid_loop`, 60 s) and re-solves the harmonic balance."""),
    ("code", """\
from gtsctl.labs.explore import PIDExplorer

pid = PIDExplorer()
pid.widget()"""),
    ("code", """\
pid.update(kp=2.0)
pid.fig"""),
    ("md", "## Exercises"),
    ("code", """\
# 1. the describing function of a symmetric dead zone, half-width 0.025 rad, slope 0.3 N m/rad, at A = 0.1 rad
answer_N = None
checks.check_dead_zone_df(answer_N, A=0.1, delta=0.025, k=0.3)"""),
    ("code", """\
# 2. does the viscous loop simulated above (Kp = 1, Ki = 0.2) have a limit cycle? (True / False)
answer_cycle = None
checks.check_cycle_exists(answer_cycle, None if sim.cycle is None else sim.cycle.amplitude)"""),
    ("code", """\
# 3. for which friction ('viscous' or 'stribeck') does the describing function miss the cycle?
answer_fails = None
checks.check_df_fails(answer_fails)"""),
]

LABS["lab6_robustness"] = [
    ("md", """\
# Lab 6 — Robustness of feedback linearization when the model is wrong

The FL law cancels the smooth model's nonlinearities exactly. The real plant has the exact dead zone, Stribeck
friction with stiction, and parameters that are not what the design assumed. This lab applies the paper's law
(designed on the smooth Table 1 model, poles at -3) to plants that differ, and looks at the claims
"complete tracking without steady-state error" and "the fewest switchings".

The sharpest effect is at standstill: the law compensates friction with `a_i sign(omega_m)`, which jumps by `2 a1`
when the motor speed crosses zero. At `omega_m = 0` exactly, the convention `sign(0) = 0` decides the torque: a
**knife edge**."""),
    ("code", SETUP),
    ("code", """\
rows = {}
for plant, friction in (("smooth", "viscous"), ("hybrid4", "viscous"), ("physical", "viscous"), ("physical", "stribeck")):
    res = gtsctl.simulate(plant, friction=friction)
    rows[plant, friction] = res
    print(f"{plant:8s} {friction:8s}: r - theta_l(10 s) = {res.r - res.theta_l[-1]:+.3e} rad, "
          f"{res.mode_switches():3d} switches, max |tau| = {np.max(np.abs(res.tau)):.3g} N m")"""),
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

Each change re-simulates event-exact on the compiled engine (`gtsctl.FastClosedLoop`), so stiction and the
switch counts are exact."""),
    ("code", """\
from gtsctl.labs.explore import RobustnessExplorer

robust = RobustnessExplorer()
robust.widget()"""),
    ("code", """\
robust.update(friction="stribeck", J_l_error=20.0)
print(robust.info)
robust.fig"""),
    ("md", """\
## A small study

The study `analysis/robustness.py` sweeps these errors systematically; here a few points of it. A quick run
(`GTSCTL_LAB_QUICK=1`) takes fewer."""),
    ("code", """\
errors = (-20.0, 20.0) if QUICK else (-20.0, -10.0, 0.0, 10.0, 20.0)
print("J_l error  plant/friction     r - theta_l(10 s)  switches")
for e in errors:
    for plant, friction in (("hybrid4", "viscous"), ("physical", "stribeck")):
        robust.update(plant=plant, friction=friction, J_l_error=e, gap_error=0.0)
        print(f"{e:+6.0f} %   {plant:8s}/{friction:8s}  {robust.info['error']:+.3e} rad   {robust.info['switches']}")"""),
    ("md", "## Exercises"),
    ("code", """\
# 1. by how much does the FL torque jump when omega_m crosses zero (|omega_m| < v_sw)? [N m]
answer_jump = None
checks.check_compensation_jump(answer_jump)"""),
    ("code", """\
# 2. on which plant does the paper's law end without steady-state error: 'smooth', 'hybrid4' or 'physical'?
answer_plant = None
checks.check_zero_error_plant(answer_plant)"""),
]


def notebook(cells: list[tuple[str, str]]) -> nbformat.NotebookNode:
    nb = nbformat.v4.new_notebook()
    nb.metadata = {"kernelspec": {"display_name": "Python 3", "language": "python", "name": "python3"},
                   "language_info": {"name": "python"}}
    for i, (kind, src) in enumerate(cells):
        cell = nbformat.v4.new_markdown_cell(src) if kind == "md" else nbformat.v4.new_code_cell(src)
        cell["id"] = f"c{i:02d}"
        nb.cells.append(cell)
    return nb


def write(folder: Path = HERE) -> list[Path]:
    """Write every lab to ``folder``; returns the paths."""
    paths = []
    for name, cells in LABS.items():
        path = folder / f"{name}.ipynb"
        nbformat.write(notebook(cells), path)
        paths.append(path)
    return paths


if __name__ == "__main__":
    for path in write(Path(sys.argv[1]) if len(sys.argv) > 1 else HERE):
        print(path)
