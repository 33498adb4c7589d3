"""Clock jumps: a log whose stamps step back by seconds (an NTP step, a clock reset).

Small reversals (a polling recorder writing a few lines out of order) are re-sorted by
:func:`trispec.pipeline.sync.clean_stamps`; a step back of more than
:data:`CLOCK_STEP_MIN_S` that stays back is re-sorted too, but warned about
(:func:`clock_step_warnings`).  A step back longer than
``Config.min_clock_jump_s`` is something else: after it, the log covers a stretch of
time a second time, and re-sorting would interleave two passes of the train over the
same seconds, pairing forces with the slip of another moment (a "valid" curve with a
wrong COF).  Which pass holds the right stamps cannot be told from the log, so:

* the stretch covered twice is refused in that log, in both passes, and counted with
  the line numbers of the jump (the cycles there are rejected ``data_gap``);
* a jump in all of ``adcs.log``, ``counters.log`` and ``tacho.log`` at the same moment
  (one recorder clock for the logs a curve is made of) keeps both passes of those logs
  (and of any other log jumping with them): they agree with each other;
* otherwise the two passes of a jumping log are offset against the logs that did not
  jump: its shorter pass is refused as well (the longer is taken to agree with the
  others), and the note says so.
"""

from __future__ import annotations

import dataclasses

import numpy as np

#: jumps of different logs closer than this [s] in their first pass are "the same moment"
SAME_MOMENT_S = 2.0

#: the logs every curve is made of (forces, wheel and train speeds)
REQUIRED = ("adcs", "counters", "tacho")


def clock_jumps(t_ns: np.ndarray, min_jump_s: float) -> np.ndarray:
    """Indices ``i`` (in written order) after which the stamps step back by more than
    ``min_jump_s`` seconds: ``t[i + 1] < t[i] - min_jump_s``."""
    t = np.asarray(t_ns, np.int64)
    if len(t) < 2:
        return np.zeros(0, np.intp)
    return np.flatnonzero(np.diff(t) < -int(min_jump_s * 1e9))


def refuse_clock_jumps(logs: dict, min_jump_s: float, notes: list, drop_rows) -> dict:
    """``logs`` without the samples a clock jump makes ambiguous (see the module notes).

    Parameters
    ----------
    logs : dict of str to LogTable or None
    min_jump_s : float
        ``Config.min_clock_jump_s`` [s].
    notes : list of str
        Appended: one note per jumping log (its lines, the jump, what was refused).
    drop_rows : callable
        ``drop_rows(table, bad_mask, notes, what) -> table`` (the sync stage's counted
        row dropper).
    """
    jumps = {}
    for key, tab in logs.items():
        if tab is not None and len(tab) > 1:
            j = clock_jumps(tab.utc_ns, min_jump_s)
            if len(j):
                jumps[key] = j
    if not jumps:
        return logs
    moments = {k: logs[k].utc_ns[j] for k, j in jumps.items()}

    def same_moment(a, b):
        return a in moments and b in moments and np.min(
            np.abs(moments[a][:, None] - moments[b][None, :]), axis=0).max() <= SAME_MOMENT_S * 1e9

    # one clock for the logs a curve is made of: both passes agree with each other
    required = [k for k in REQUIRED if logs.get(k) is not None and len(logs[k]) > 1]
    common = bool(required) and all(same_moment(k, required[0]) for k in required)
    out = dict(logs)
    for key, j in jumps.items():
        tab = logs[key]
        t = np.asarray(tab.utc_ns, np.int64)
        bad = np.zeros(len(t), bool)
        shared = common and same_moment(key, required[0])
        pos = np.arange(len(t))
        lines = np.asarray(tab.line) if len(tab.line) == len(t) else pos + 1
        for i in j:  # one iteration per jump (a handful), not per sample
            lo, hi = t[i + 1], t[i]
            bad |= (t >= lo) & (t <= hi)          # the stretch covered twice
            if not shared:                         # offset against the other logs
                before, after = pos <= i, pos > i
                bad |= before if before.sum() < after.sum() else after
        back = ", ".join(f"{(t[i] - t[i + 1]) * 1e-9:.1f} s at line {int(lines[i + 1])}"
                         for i in j[:3]) + (", ..." if len(j) > 3 else "")
        why = ("in the force and speed logs at once: the stretch covered twice refused"
               if shared else
               "in this log only: it is offset against the other logs by the jump, so its "
               "shorter part and the stretch covered twice refused")
        out[key] = drop_rows(tab, bad, notes,
                             f"samples refused after the clock jumped back ({back}; {why})")
    return out


#: A step back of the stamps shorter than this [s] is a few lines written out of order
#: (re-sorted, a note); longer ones, up to ``Config.min_clock_jump_s``, are warned about.
CLOCK_STEP_MIN_S = 0.05


def clock_step_warnings(logs: dict, min_jump_s: float) -> list[str]:
    """Warnings for stamps that step back by more than :data:`CLOCK_STEP_MIN_S` and less
    than ``min_jump_s`` and stay back (the next five lines still before the step).

    Such a step is re-sorted like a few lines out of order, but it is no polling: the
    log's clock was set back (a third recorder written from the contract alone: 0.3 s
    of counters.log; the curves after it were offset by the step against the other
    logs, COF off by up to -0.14, and stayed valid, with no word).  Which side of the
    step is right cannot be told from the log; the warning names the file, the line and
    the size.  A lone early stamp (the lines after it back at the old level) is no step.
    """
    out = []
    for key in ("adcs", "counters", "tacho", "gps"):
        tab = logs.get(key)
        if tab is None or len(tab) < 8:
            continue
        t = tab.utc_ns
        d = np.diff(t)
        # the steps back that clock_jumps leaves to re-sorting
        back = np.setdiff1d(clock_jumps(t, CLOCK_STEP_MIN_S), clock_jumps(t, min_jump_s))
        steps = []
        for i in back[:50]:          # loop over the (few) candidate steps, not samples
            nxt = t[i + 1:i + 7]
            if len(nxt) == 6 and bool(np.all(nxt < t[i])):
                steps.append(i)
        if steps:
            i = steps[0]
            more = f" (and {len(steps) - 1} more)" if len(steps) > 1 else ""
            size = (t[i] - t[i + 1] + float(np.median(d))) * 1e-9   # against one step on
            out.append(f"{tab.path.name} line {int(tab.line[i + 1])}: the stamps step back "
                       f"by {size:.3f} s{more}, a clock set back by less "
                       f"than min_clock_jump_s = {min_jump_s:g} s: the lines are re-sorted "
                       "by time, the cycles around the step may be wrong, and if only this "
                       "log stepped every later curve is offset by the step against the "
                       "others")
    return out
