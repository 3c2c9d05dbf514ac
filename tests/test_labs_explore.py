"""The labs' explorers, headless: a changed control re-simulates and changes the figure's data."""

import io
import math
import time

import numpy as np
import pytest

import gtsctl

from gtsctl.labs import explore as E
from gtsctl.params import TABLE1


def _changed(ex, line, **change):
    before = ex.line_data(line).copy()
    ex.update(**change)
    after = ex.line_data(line)
    return before.shape != after.shape or not np.array_equal(before, after)


def test_backlash_explorer_rho_and_gap():
    ex = E.BacklashExplorer()
    assert _changed(ex, "Ts", rho=5.0)
    assert not _changed(ex, "Dead", rho=50.0), "Dead(q) does not depend on rho"
    assert _changed(ex, "Dead", gap=2.0)
    # eq. 12's bound |Ts - Dead| < ln(2)/rho (backlash.smooth_dead_zone docstring)
    assert ex.info["max_error"] < math.log(2.0) / 50.0
    assert ex.info["bound"] == pytest.approx(math.log(2.0) / 50.0, rel=1e-12)


def test_friction_explorer_lines_meet_at_v_sw():
    ex = E.FrictionExplorer()
    assert _changed(ex, "stribeck", F_s=2.0)
    i = ex.info
    # the lines meet at v_sw (eq. 6): a1 + b1 v = a2 + b2 v
    assert i["a1"] + i["b1"] * i["v_sw"] == pytest.approx(i["a2"] + i["b2"] * i["v_sw"], rel=1e-9)
    assert i["a1"] == pytest.approx(2.0, rel=1e-12), "d1 is the tangent at 0+, value F_s"


def test_pole_explorer_faster_poles_more_torque():
    ex = E.PoleExplorer()
    slow = dict(ex.info)
    assert _changed(ex, "theta_l", pole=6.0)
    assert _changed(ex, "tau", pole=8.0)
    ex.update(pole=6.0)
    # the smooth loop is the linear chain; poles at -6 are faster and ask more torque than at -3
    assert ex.info["settling_time"] < slow["settling_time"]
    assert ex.info["peak_torque"] > slow["peak_torque"]
    assert "poles at -6" in ex.title and ex.fig._suptitle.get_text() == ex.title
    # issue 19: lab 2 said the torque peak is at the start; it is for poles at -6 (the first
    # sample), not at -3 (about 0.93 s, where the FL torque reaches -1.556 N m)
    assert ex.info["peak_time"] < 0.05
    assert 0.5 < slow["peak_time"] < 1.5


def test_gap_explorer_resimulates_events():
    ex = E.GapExplorer(t_eval=101)
    assert ex.info["hybrid4_switches"] == 4  # README table: hybrid4, 4 switches (event-driven)
    assert _changed(ex, "q", gap=2.0)
    assert ex.line_data("gap_r")[1, 0] == pytest.approx(2.0 * 0.001, rel=1e-12)


def test_stiffness_explorer_moves_the_resonance():
    ex = E.StiffnessExplorer()
    assert _changed(ex, "contact", stiffness=10.0)
    # omega_n = sqrt(k (1/J_m + k_g^2/J_l)) = sqrt(10 * 150)
    assert ex.info["omega_n"] == pytest.approx(math.sqrt(1500.0), rel=1e-12)
    assert not _changed(ex, "rigid", stiffness=3.0), "the rigid-contact reference does not depend on k"


def test_pid_explorer_gains_and_friction():
    ex = E.PIDExplorer(t_final=30.0)
    assert _changed(ex, "q", kp=2.0)
    assert _changed(ex, "q", friction="stribeck")


def test_pid_explorer_says_diverged_and_finds_stick_slip():
    """Issue 19: a divergent loop was labelled "no cycle", the stick-slip cycle was missed in 60 s."""
    ex = E.PIDExplorer()
    ex.update(_refine=False, kp=3.0)
    # Kp = 3 on the viscous loop: |q| passes the detector's 1e8 bound at t = 23.66 s (simulate_pid_loop)
    assert ex.info["status"] == "diverged" and "diverged" in ex.title and "no cycle" not in ex.title
    ex.update(kp=1.0, friction="stribeck")
    # 1000 s of the Stribeck loop: the cycle of lab 5, A = 1.477 rad, omega = 0.1355 rad/s
    # (simulate_pid_loop at 100 samples/s, 5 periods agreeing to 2e-5)
    cyc = ex.info["simulated"]
    assert ex.info["status"] == "cycle"
    assert cyc.amplitude == pytest.approx(1.477, rel=5e-3) and cyc.omega == pytest.approx(0.1355, rel=5e-3)
    assert "stribeck: simulated A = 1.48 rad" in ex.title


def test_pid_explorer_previews_a_long_run():
    """The first picture of a 1000 s stick-slip run is its first 100 s, on the axes of the whole run."""
    ex = E.PIDExplorer()
    ex.update(_refine=False, friction="two-line")
    assert ex.info["status"] == "simulating" and "the first 100 s shown" in ex.title
    loop = gtsctl.PIDLoop(ex.params, gtsctl.PIDGains(1.0, 0.2, 0.02), friction="two-line", r=1.0)
    # independent: the library's run of 100 s at the same 50 samples/s, reduced by the same envelope
    pre = gtsctl.simulate_pid_loop(loop, t_final=100.0, t_eval=100 * 50 + 1)
    width = ex.fig.axes[0].bbox.width
    np.testing.assert_array_equal(ex.line_data("q"), np.vstack(E.envelope(pre.t, pre.q, width / 10.0)))
    preview_xlim = ex.fig.axes[0].get_xlim()
    assert ex.refine_now() and ex.info["status"] == "cycle"
    full = gtsctl.simulate_pid_loop(loop, t_final=1000.0, t_eval=1000 * 50 + 1)
    np.testing.assert_array_equal(ex.line_data("q"), np.vstack(E.envelope(full.t, full.q, width)))
    # the preview is the same trajectory: the whole run's first 100 s agree with it (to the last
    # step, which the 100 s run clips at its end)
    assert np.max(np.abs(full.q[:pre.q.size] - pre.q)) < 1e-9
    assert ex.fig.axes[0].get_xlim() == preview_xlim, "the whole run keeps the preview's axes"
    assert not ex.lines["span"].get_visible() and ex.line_data("span").shape[1] == 0
    # a preview replaced by another change before its run (update without refine): the axes as without it
    before = ex.fig.axes[0].get_xlim(), ex.fig.axes[0].get_ylim()
    ex.update(_refine=False, kp=1.3)
    assert ex.info["status"] == "simulating"
    ex.update(kp=1.0)  # kept: no preview
    assert (ex.fig.axes[0].get_xlim(), ex.fig.axes[0].get_ylim()) == before and not ex._previewing
    ex.close()


def test_pid_explorer_preview_leaves_the_axes_as_without_it(monkeypatch):
    with_preview = E.PIDExplorer(friction="stribeck")
    monkeypatch.setattr(E.PIDExplorer, "PREVIEW", math.inf)
    without = E.PIDExplorer(friction="stribeck")
    for change in ({}, {"kp": 1.2}, {"kp": 0.6}):
        with_preview.update(**change), without.update(**change)
        ax, ref = with_preview.fig.axes[0], without.fig.axes[0]
        assert (ax.get_xlim(), ax.get_ylim()) == (ref.get_xlim(), ref.get_ylim()), change
        assert with_preview.title == without.title
        np.testing.assert_array_equal(with_preview.line_data("q"), without.line_data("q"))
    with_preview.close(), without.close()


def test_pid_explorer_predicts_after_the_first_picture():
    pytest.importorskip("ipywidgets")
    ex = E.PIDExplorer(t_final=30.0)
    full = ex.line_data("predicted").copy()
    ex.update(_refine=False, kp=1.5)
    assert ex.line_data("predicted").shape[1] == 0 and ex.title.endswith("predicting ...")
    assert ex.info["predicted"] is None
    assert ex.refine_now() and "predicting" not in ex.title
    # the explorer draws predict_pid_loop's stable cycle of its loop at kp = 1.5 (consistency with the
    # function it calls; the harmonic balance itself is tested in tests/test_harmonic_balance.py): there
    # is one (A = 0.340 rad), so exactly one answer is right, not "a cycle or none"
    want = [c for c in gtsctl.predict_pid_loop(gtsctl.PIDLoop(ex.params, gtsctl.PIDGains(1.5, 0.2, 0.02), r=1.0))
            if c.stable]
    assert len(want) == 1 and ex.line_data("predicted").shape[1] > 0 and "no stable cycle" not in ex.title
    assert ex.info["predicted"].amplitude == pytest.approx(want[0].amplitude, rel=1e-12)
    assert full.shape[1] > 0, "kp = 1 (the default): the DF predicts a stable cycle (lab 5)"
    ex.widget()
    assert ex.boxes["kp"].value == pytest.approx(1.5), "the slider starts at the explorer's value"
    pictures = []
    ex.image.observe(lambda change: pictures.append(change["new"]), names="value")
    ex.boxes["kp"].value = 1.2
    assert len(pictures) == 2, "the simulated picture first, then the one with the prediction"
    assert "predicted A" in ex.label.value
    # a setting computed before (kp = 1.5 above) is kept: one picture, with the prediction
    pictures.clear()
    ex.boxes["kp"].value = 1.5
    assert len(pictures) == 1 and "predicted A" in ex.label.value
    assert ex.info["predicted"].amplitude == pytest.approx(want[0].amplitude, rel=1e-12)
    assert not ex.boxes["kp"].continuous_update, "a slow explorer acts on release"
    plain = E.PoleExplorer()
    assert not plain.refine_now(), "nothing to refine: one picture per change"
    # set() moves the widget's control: one change, the same two pictures, no static copy
    pictures.clear()
    assert ex.set(kp=2.0) is ex and ex.boxes["kp"].value == pytest.approx(2.0) and pictures
    assert "kp=2" in repr(ex) and ex.values["kp"] == pytest.approx(2.0)


def _wait_for_prefetch(ex):
    for job in list(ex._jobs.values()):
        job.future.result(timeout=120)


def test_pid_explorer_kept_and_prefetched_settings_are_the_direct_computation():
    """A friction computed in the background, then shown, draws what the direct calls give, bit for bit."""
    pytest.importorskip("ipywidgets")
    ex = E.PIDExplorer(t_final=30.0)
    ex.PREFETCH_DELAY = 0.0
    ex.widget()  # the widget prefetches two-line and stribeck for the default gains
    _wait_for_prefetch(ex)
    assert sorted(k[3] for k in ex._runs) == ["stribeck", "two-line", "viscous"]
    pictures = []
    ex.image.observe(lambda change: pictures.append(change["new"]), names="value")
    ex.boxes["friction"].value = "stribeck"
    assert len(pictures) == 1, "computed in the background: one picture, with the prediction"
    # independent of the explorer's runs: the library's calls on the same loop (explore.PIDExplorer.T_FINAL:
    # 50 samples/s for stick-slip), reduced by the same envelope
    loop = gtsctl.PIDLoop(ex.params, gtsctl.PIDGains(1.0, 0.2, 0.02), friction="stribeck", r=1.0)
    sim = gtsctl.simulate_pid_loop(loop, t_final=30.0, t_eval=30 * 50 + 1)
    want = np.vstack(E.envelope(sim.t, sim.q, ex.fig.axes[0].bbox.width))
    np.testing.assert_array_equal(ex.line_data("q"), want)
    cycles = [c for c in gtsctl.predict_pid_loop(loop) if c.stable]
    got = ex.info["predicted"]
    assert (got is None) == (not cycles) and (got is None or got.amplitude == cycles[0].amplitude)
    assert ex.info["status"] == sim.detection.status
    # back to viscous: kept from the first picture, the same lines as at construction
    first = E.PIDExplorer(t_final=30.0)
    ex.boxes["friction"].value = "viscous"
    for name in ("q", "predicted"):
        np.testing.assert_array_equal(ex.line_data(name), first.line_data(name))
    assert ex.title == first.title
    ex.close(), first.close()


def test_pid_explorer_drops_the_prefetch_of_gains_left_behind():
    pytest.importorskip("ipywidgets")
    ex = E.PIDExplorer(t_final=30.0)
    ex.PREFETCH_DELAY = 60.0  # nothing starts during the test
    ex.widget()
    assert sorted(k[3] for k in ex._jobs) == ["stribeck", "two-line"]
    ex.boxes["kp"].value = 1.2
    assert {k[:3] for k in ex._jobs} == {(1.2, 0.2, 0.02)}, "only the current gains are prefetched"
    t0 = time.perf_counter()
    ex.boxes["friction"].value = "two-line"  # queued, not started: computed at once, not waited for
    assert time.perf_counter() - t0 < ex.PREFETCH_DELAY / 2
    assert (1.2, 0.2, 0.02, "two-line") in ex._runs and "two-line: simulated" in ex.title
    # viscous at kp = 1.2 is kept from the kp change: only stribeck is left to prefetch
    assert list(ex._jobs) == [(1.2, 0.2, 0.02, "stribeck")]
    ex.close()
    assert not ex._jobs and ex._pool is None


def test_robustness_explorer_plant_and_errors():
    ex = E.RobustnessExplorer(t_eval=101, plant="smooth")
    assert abs(ex.info["error"]) < 1e-6  # the design model: no steady-state error (linear chain)
    assert _changed(ex, "theta_l", plant="hybrid4")
    assert _changed(ex, "theta_l", J_l_error=20.0)


def test_robustness_explorer_kept_settings_are_the_direct_computation():
    ex = E.RobustnessExplorer(t_eval=101)
    for friction in ("stribeck", "two-line", "viscous", "stribeck"):  # the second stribeck: kept
        ex.update(friction=friction)
        # independent of the explorer's runs: FastClosedLoop on the same plant, as the lab's cell would call it
        res = gtsctl.FastClosedLoop("physical", params=TABLE1, design_params=TABLE1, friction=friction).simulate(
            t_eval=np.linspace(0.0, 10.0, 101))
        np.testing.assert_array_equal(ex.line_data("tau"), np.vstack([res.t, res.tau]))
        assert ex.info["switch_count"] == res.switch_count and ex.title.startswith(f"physical/{friction}:")
    n = len(ex._runs)
    ex.update(plant="hybrid4"), ex.update(friction="two-line")  # no friction on hybrid4: the same run
    assert len(ex._runs) == n + 1 and ex.title.startswith("hybrid4/viscous:")
    ex.close()


def test_unknown_control_is_an_error():
    with pytest.raises(TypeError, match="unknown controls"):
        E.PoleExplorer(poles=3.0)


def test_widget_builds_and_a_change_redraws():
    pytest.importorskip("ipywidgets")
    ex = E.BacklashExplorer()
    box = ex.widget()
    before = ex.line_data("Ts").copy()
    ex.boxes["rho"].value = 5.0  # what moving the slider does
    assert ex.values["rho"] == pytest.approx(5.0)
    assert not np.array_equal(before, ex.line_data("Ts"))
    assert "rho = 5 " in ex.label.value  # the title is an HTML label, not in the picture
    assert box.children[1] is ex.label and box.children[2] is ex.image
    assert ex.boxes["rho"].continuous_update, "fast explorers re-simulate while the slider moves"
    png = ex.image.value
    ex.boxes["gap"].value = 2.0
    assert ex.image.value != png and ex.image.value[:8] == b"\x89PNG\r\n\x1a\n"  # a new picture


def _pixels(png):
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=int)


def _legend_rings(ex, shape):
    """Pixels within 2 px of a legend's frame (image rows top-down): the only place where the blit
    (legend pixels put back) and a full draw (legend drawn over the lines) may differ, at the
    antialiased edge of the frame where a line passes under it."""
    ring = np.zeros(shape[:2], dtype=bool)
    h = shape[0]
    for leg in ex._legends():
        bb = leg.get_window_extent(ex.fig.canvas.get_renderer())
        r0, r1 = int(h - bb.y1) - 2, int(h - bb.y0) + 3
        c0, c1 = int(bb.x0) - 2, int(bb.x1) + 3
        ring[max(r0, 0):r1, max(c0, 0):c1] = True
        ring[r0 + 5:r1 - 5, c0 + 5:c1 - 5] = False
    return ring


@pytest.mark.parametrize("name, control, values", [
    ("PoleExplorer", "pole", (3.5, 3.6, 6.0)),  # 3.6 reuses the background, 6.0 changes the limits
    ("BacklashExplorer", "rho", (5.0, 5.5, 60.0)),  # two legends
    ("GapExplorer", "gap", (1.25, 3.0)),
])
def test_blitted_picture_is_the_full_draw_without_the_title(name, control, values):
    # independent implementation: matplotlib's own full draw (render(blit=False)); the blitted
    # picture must match it pixel for pixel below the title strip (top = 0.9 of the figure)
    ex = getattr(E, name)()
    for v in values:
        ex.update(**{control: v})
        fast, full = _pixels(ex.render()), _pixels(ex.render(blit=False))
        assert fast.shape == full.shape
        # the title strip, above the top axes (margins top = 0.9) and the antialiased edge of their
        # spine (0.8 pt: 1.6 pixels at Explorer.scale = 2, half of it over the row above)
        top = int(0.1 * fast.shape[0]) - 2
        differ = (fast != full).any(axis=-1)
        differ[_legend_rings(ex, fast.shape)] = False
        assert not differ[top:].any(), f"{control} = {v}: blitted picture differs in {differ[top:].sum()} pixels"
        assert (full[:top] != 255).any() and not (fast[:top] != 255).any(), "title only in the full draw"


def test_background_reused_only_while_the_limits_stay():
    ex = E.BacklashExplorer()
    ex.render()
    n = ex.redraws
    lim = ex.fig.axes[1].get_ylim()
    png = ex.render()
    ex.update(rho=ex.values["rho"] * 1.05)  # the error curve moves a little: limits kept
    assert ex.fig.axes[1].get_ylim() == lim
    assert ex.render() != png and ex.redraws == n, "same limits: lines redrawn on the cached background"
    ex.update(rho=10.0 * ex.values["rho"])  # the error shrinks ~10x: fills < KEEP_FILL, limits follow
    assert ex.fig.axes[1].get_ylim() != lim
    ex.render()
    assert ex.redraws == n + 1, "new limits: the background is drawn again"
    d = ex.line_data("bound")[1, 0]
    lo, hi = ex.fig.axes[1].get_ylim()
    assert lo < d < hi, "the data stay inside the limits"
    rho = ex.values["rho"]
    for _ in range(2):  # jumping between two scales: two backgrounds, then both are reused
        ex.update(rho=rho / 10.0)
        ex.render()
        ex.update(rho=rho)
        ex.render()
    n = ex.redraws
    for _ in range(3):
        ex.update(rho=rho / 10.0)
        ex.render()
        ex.update(rho=rho)
        ex.render()
    assert ex.redraws == n, "limits seen before: their background is reused"


def test_keep_limits_rule():
    import matplotlib.pyplot as plt

    from gtsctl.labs.figure import _keep_limits

    fig, ax = plt.subplots()
    ax.set_xlim(0.0, 10.0, auto=None)
    ax.set_ylim(0.0, 10.0, auto=None)
    old = (ax.get_xlim(), ax.get_ylim())
    ax.set_xlim(1.0, 9.0, auto=None)  # inside, 80 % >= 40 %: kept
    ax.set_ylim(4.0, 6.0, auto=None)  # inside, 20 % < 40 %: follows
    _keep_limits(ax, old, 0.4)
    assert ax.get_xlim() == (0.0, 10.0) and ax.get_ylim() == (4.0, 6.0)
    ax.set_xlim(-1.0, 9.0, auto=None)  # out on the left: union (-1, 10), widened by 0.25 * 10 on the left
    _keep_limits(ax, ((0.0, 10.0), (4.0, 6.0)), 0.4, grow=0.25)
    assert ax.get_xlim() == pytest.approx((-3.5, 10.0), abs=1e-12)
    ax.set_xscale("log")
    ax.set_xlim(10.0, 1e3, auto=None)  # a log axis counts decades: 2 of 4 decades = 50 %: kept
    _keep_limits(ax, ((1.0, 1e4), (4.0, 6.0)), 0.4)
    assert ax.get_xlim() == pytest.approx((1.0, 1e4), rel=1e-12)
    assert ax.get_autoscalex_on() and ax.get_autoscaley_on(), "autoscaling stays on"
    plt.close(fig)


def test_envelope_draws_the_same_pixels_from_fewer_samples():
    # reference: matplotlib's own drawing of all 50001 samples (a 1000 s stick-slip-like signal at
    # 50 samples/s: square corners every ~1 s, a slow envelope) on 1280 pixel columns; the M4
    # reduction (first, min, max, last of each column) must put every dark pixel within one pixel
    # of the full drawing's, both ways (the antialiased edges of the strokes differ a little)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from gtsctl.labs.figure import envelope

    t = np.linspace(0.0, 1000.0, 50001)
    y = np.sin(0.135 * t) * np.sign(np.sin(2.9 * t)) + 0.01 * np.sin(37.0 * t)

    def picture(x, yy):
        fig = Figure(figsize=(6.4, 2.8), dpi=200)  # 1280 x 560 pixels, the PID explorer's at scale 2
        FigureCanvasAgg(fig)
        ax = fig.add_axes((0, 0, 1, 1))
        ax.plot(x, yy, lw=0.8, color="k")
        ax.set_xlim(0, 1000)
        ax.set_ylim(-1.2, 1.2)
        ax.axis("off")
        fig.canvas.draw()
        return np.asarray(fig.canvas.buffer_rgba())[..., 0] < 128  # dark pixels

    def far(a, b):  # pixels of a with no pixel of b among their 8 neighbours or themselves
        near = np.zeros_like(b)
        for dy in (-1, 0, 1):
            for dx in (-1, 0, 1):
                near |= np.roll(np.roll(b, dy, 0), dx, 1)
        return int((a & ~near).sum())

    xs, ys = envelope(t, y, 1280)
    assert len(xs) <= 4 * 1280 and xs[0] == t[0] and xs[-1] == t[-1]
    assert ys.max() == y.max() and ys.min() == y.min()
    full, fewer = picture(t, y), picture(xs, ys)
    assert full.sum() > 0.05 * full.size  # a dense signal: a real test of the reduction
    assert far(full, fewer) == 0 and far(fewer, full) == 0
    # a plain thinning to fewer samples than that loses corners beyond a pixel (the test can fail)
    step = len(t) // len(xs) + 1
    assert far(full, picture(t[::step], y[::step])) > 1000


def test_plan_explorer_shows_what_a_plan_excites():
    ex = E.PlanExplorer()
    p = gtsctl.TABLE1
    # the default chirp of 3 N m (gtsctl.identify.design: twice F_s) crosses the gap both ways, beyond v_sw
    assert ex.info["right_flank"] and ex.info["left_flank"] and ex.info["max_speed"] > p.v_sw
    assert ex.line_data("gap_r")[1, 0] == pytest.approx(p.alpha_r, rel=1e-12)
    assert _changed(ex, "q", kind="prbs")
    # below the breakaway torque F_s = 1.5 N m (eq. 3, erratum E1) the motor does not move from rest
    ex.update(tau_max=1.0)
    assert not ex.info["moves"] and not ex.info["right_flank"] and ex.info["max_speed"] == 0.0
    assert "neither" in ex.title
