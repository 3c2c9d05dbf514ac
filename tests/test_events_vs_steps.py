"""Quick run of analysis/events_vs_steps.py: the table, the event switch count, the first contact."""

import csv
import math

import numpy as np
import pytest

from gtsctl.simulation.events import fl_feedback, simulate_events
from gtsctl.params import TABLE1


@pytest.fixture(scope="module")
def mod(load_analysis):
    return load_analysis("events_vs_steps")


@pytest.fixture(scope="module")
def quick(mod, tmp_path_factory):
    out = tmp_path_factory.mktemp("evs")
    return out, mod.run(out, quick=True)


def test_table_exists_with_finite_numbers(quick, mod):
    out, comp = quick
    with (out / "events_vs_steps.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert [r["method"] for r in rows] == ["events"] + ["plain RK45"] * len(mod.MAX_STEPS_QUICK)
    assert [float(r["max_step_s"]) for r in rows[1:]] == list(mod.MAX_STEPS_QUICK)
    for r in rows:
        for key in ("wall_time_s", "theta_l_10s_rad"):
            assert math.isfinite(float(r[key]))
        contacts = [float(c) for c in r["contact_instants_s"].split()]
        assert contacts and all(0.0 <= c <= 10.0 for c in contacts)
        # every contact instant is an entry into contact, i.e. a mode switch: switches >= contacts
        assert int(r["switch_count"]) >= len(contacts) and int(r["nfev"]) > 0
    md = (out / "events_vs_steps.md").read_text()
    assert "| events |" in md and "**Verdict:**" in md and "nan" not in md


def test_event_row_switch_count_is_what_simulate_events_reports(quick):
    # independent re-run of simulate_events on the same scenario; the table must carry its
    # switch_count and contact-entry events unchanged (exact integers / same floats).
    _, comp = quick
    ev = simulate_events("hybrid4", fl_feedback(-3.0, r=2.0, params=TABLE1), (2.0, 0.5, 10.0, 1.0), 10.0, params=TABLE1)
    row = comp.rows[0]
    assert row.method == "events"
    assert row.switch_count == ev.switch_count
    entries = [e.t for e in ev.events if not (e.old_mode & 1) and (e.new_mode & 1)]
    assert list(row.contacts) == pytest.approx(entries, rel=0, abs=1e-12)


def test_plain_first_contact_within_max_step_of_event_contact(quick):
    # The plain solver sees the gap close only at its steps, so its first contact sample
    # lies after the true instant by at most one step <= max_step (tolerance: max_step).
    _, comp = quick
    ev_first = comp.rows[0].contacts[0]
    for row in comp.rows[1:]:
        assert abs(row.contacts[0] - ev_first) <= row.max_step


def test_contact_entries_and_switch_times_on_hand_sequences(mod):
    # hand-made mode sequence: 2 -> 3 (contact on at t=1) -> 2 (off at 2) -> 1 (on at 3)
    t = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    m = np.array([2, 3, 2, 1, 1])
    assert mod.contact_entries(t, m).tolist() == [1.0, 3.0]
    assert mod.switch_times(t, m).tolist() == [1.0, 2.0, 3.0]


def _row(mod, method, h, wall, sw, contacts, th):
    return mod.RunRow(method, h, wall, sw, tuple(contacts), th, 1, np.zeros(1), np.zeros(1))


def test_loss_verdict_reports_loss_and_match(mod):
    ev = _row(mod, "events", math.inf, 0.1, 4, (0.0013, 1.1454), 1.9986)
    missing = _row(mod, "plain RK45", 1e-3, 2.9, 3, (0.0013,), 3.7535)
    v = mod.loss_verdict(ev, [missing])
    assert v.startswith("Without events, every plain run loses accuracy")
    assert "finds 1 of 2 contacts" in v and "3 switches instead of 4" in v and "+1.755 rad" in v
    same = _row(mod, "plain RK45", 1e-3, 2.9, 4, (0.0014, 1.1460), 1.9987)
    v = mod.loss_verdict(ev, [same])
    assert v.startswith("Without events, no accuracy lost") and "29x" in v
    assert mod.loss_verdict(ev, [same, missing]).startswith("Without events, some plain runs")
