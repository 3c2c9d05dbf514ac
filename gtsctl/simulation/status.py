"""The status codes of every simulation run: one set for the event engine, the fast path and batches.

A compiled run returns one of these integers (``RawRun.status``, ``BatchResult.status``, a
sweep table's ``status`` column); :data:`STATUS_NAMES` gives its name.  The state-decided
fast path (``engine='ivp'``) uses the same codes: it can end 'ok', 'budget' (``max_steps``
spent), 'diverged' (a non-finite state) or 'step too small'.

Examples
--------
>>> STATUS_NAMES[ST_BUDGET], STATUS_NAMES[ST_STEP_TOO_SMALL]
('budget', 'step too small')
"""

ST_OK = 0
ST_CHATTER = 1
ST_BUDGET = 2
ST_DIVERGED = 3
ST_STEP_TOO_SMALL = 4
ST_BAD_INITIAL = 5
ST_ABORTED = 6

STATUS_NAMES = ("ok", "chattering", "budget", "diverged", "step too small", "bad initial state", "aborted")
"""Name of each status code, in order 0-6: 'ok' reached t_final; 'chattering' more than
``event_burst`` events in ``event_burst / max_event_rate`` s (the arrays end there); 'budget'
the evaluation or step budget spent; 'diverged' a state beyond ``state_limit`` or a
non-finite field; 'step too small' the integrator gave up; 'bad initial state' no mode fits
x0; 'aborted' stopped by the caller (Ctrl-C, a wall-clock budget)."""
