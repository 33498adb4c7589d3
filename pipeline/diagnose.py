"""Warnings for a run that looks wrong: never lose most of a campaign without a word.

Two kinds of evidence are checked after a run is cut into cycles:

* **Stamps unlike any recorder we know** (:meth:`trispec.pipeline.sync.TimeBase.warnings`):
  lines sharing stamps, sampling steps that scatter although the counts do not follow
  them, pulse counts that do not fit their stamps under the time base used, or more
  than 1 % of the samples dropped as stamp outliers.
* **One reason rejecting an unusual share of the run's cycles**: more than
  ``SHARE`` (30 %) of at least ``MIN_CYCLES`` (3) detected cycles.  ``incomplete`` is
  exempt (it marks the cycles cut by START and STOP, a third of a three-cycle run).
  Each warning names the likely cause and the file to look at (``CAUSES``).

The warnings go into ``runs.csv`` (column ``warnings``), ``provenance.json``, the
console and the report.  They change no result: they point a person at a run.
"""

from __future__ import annotations

#: Share of a run's cycles one reason may reject before the run is flagged.
SHARE = 0.30

#: Fewest detected cycles for a share to mean anything.
MIN_CYCLES = 3

#: Reason code -> (what it means in the data, where to look).
CAUSES: dict[str, tuple[str, str]] = {
    "data_gap": ("the logs have gaps longer than max_interp_gap_s",
                 "check adcs.log, counters.log and tacho.log for missing stretches"),
    "wheel_lifted": ("Fz fell below half its loaded level inside the cycles",
                     "check the fz gain in calibration.toml and the Fz column of adcs.log"),
    "too_slow": ("the train speed from tacho.log was below min_train_speed_kmh",
                 "check train_wheel in calibration.toml and the stamps of tacho.log"),
    "speed_unreliable": ("the tacho and cor speeds disagree by more than cor_tolerance",
                         "check train_wheel.diameter_m and cor_sensor.pulses_per_m in "
                         "calibration.toml and the stamps of tacho.log and counters.log"),
    "force_saturated": ("a force channel sat at the amplifier limit",
                        "check the force gains and the amplifier range (adcs.log)"),
    "slip_too_small": ("the traction half never reached min_slip_max_pct",
                       "check measuring_wheel and train_wheel in calibration.toml and the "
                       "stamps of counters.log and tacho.log"),
    "not_monotonic": ("zero-slip points of neighbouring cycles overlap or the halves are of "
                      "unequal length",
                      "check the stamps of counters.log and tacho.log"),
    "half_slip_unmeasured": ("too few traction-side samples near half the maximum slip to "
                             "measure cof_half_slip (the slip jumps)",
                             "check the stamps of counters.log and tacho.log"),
    "fit_failed": ("the Eq. 5.2 fit failed or fits poorly",
                   "look at the curve pictures; check the force gains in calibration.toml"),
}


def run_warnings(rows: list, time_base: dict | None = None) -> list[str]:
    """Warnings for one run (empty when nothing looks wrong).

    Parameters
    ----------
    rows : list of dict
        The run's ``classifier.csv`` rows (``reject_reason`` codes joined by ``;``).
    time_base : dict of str to TimeBase, optional
        How the counter and tacho time bases were decided (``SyncedRun.time_base``).

    Returns
    -------
    list of str
    """
    out = []
    for tb in (time_base or {}).values():
        out.extend(tb.warnings())
    n = len(rows)
    if n < MIN_CYCLES:
        return out
    counts: dict[str, int] = {}
    for r in rows:
        for code in str(r.get("reject_reason") or "").split(";"):
            if code:
                counts[code] = counts.get(code, 0) + 1
    for code, k in counts.items():
        if code == "incomplete" or k <= SHARE * n or code not in CAUSES:
            continue
        what, where = CAUSES[code]
        msg = f"{code} in {k} of {n} cycles: {what}; {where}"
        if time_base and code in ("not_monotonic", "slip_too_small", "too_slow",
                                  "speed_unreliable"):
            msg += " (time base: " + ", ".join(
                f"{tb.log} {tb.method.replace('_', ' ')}" for tb in time_base.values()) + ")"
        out.append(msg)
    return out


#: Least share of the adcs record another log must cover before the run is flagged.
MIN_OVERLAP = 0.5


def overlap_warnings(spans: dict) -> list[str]:
    """Warnings for logs that do not cover the same time as ``adcs.log``.

    A recorder whose clock is set wrong (another day, another hour) writes a log that
    does not overlap the others: the run would come out "ok" with no cycle, or with
    curves without positions, and nobody would know why.

    Parameters
    ----------
    spans : dict of str to (int, int) or None
        First and last UTC stamp [ns] of each log that was read, by file name
        (``adcs.log`` must be among them); None for a log absent or empty.

    Returns
    -------
    list of str
        One warning per log covering less than ``MIN_OVERLAP`` of the adcs record,
        naming both spans.
    """
    ref = spans.get("adcs.log")
    if not ref or ref[1] <= ref[0]:
        return []
    a0, a1 = ref
    out = []
    for name, span in spans.items():
        if name == "adcs.log" or not span:
            continue
        b0, b1 = span
        covered = max(0, min(a1, b1) - max(a0, b0)) / (a1 - a0)
        if covered < MIN_OVERLAP:
            out.append(
                f"{name} covers {_utc(b0)} .. {_utc(b1)} but adcs.log {_utc(a0)} .. "
                f"{_utc(a1)} ({100 * covered:.0f} % overlap): the logs do not overlap in "
                f"time, so {'no cycle can be cut' if name in ('counters.log', 'tacho.log') else 'its data are missing from the curves'}"
                "; check the clocks of the recorders (a wrong date, hour or time zone)")
    return out


def _utc(t_ns: int) -> str:
    import datetime as _dt

    return (_dt.datetime.fromtimestamp(int(t_ns) // 1_000_000_000, _dt.timezone.utc)
            .strftime("%Y-%m-%d %H:%M:%S"))
