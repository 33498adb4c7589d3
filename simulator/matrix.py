"""The robustness matrix: one simulated campaign per recorder variant of the contract.

Each case is a campaign written to the same contract by a different recorder: one
field reality alone (every name of :class:`~trispec.simulator.config.Realities`), one
recorder setting alone (over the physical realities: vibration noise, spikes, zero
drift), and everything together.  ``tests/test_robustness.py`` runs the matrix on short
runs; ``benchmarks/bench_robustness.py`` on longer ones and prints the table the README
shows.
"""

from __future__ import annotations

import dataclasses

from .config import Realities, SimConfig

__all__ = ["PHYSICAL", "RECORDER_CASES", "robustness_config", "case_names"]

#: The realities every recorder-setting case carries (a recorder never writes clean forces).
PHYSICAL = ("vibration_noise", "spikes", "zero_drift")

#: Recorder settings inside the contract (trispec-format.md part C), one at a time:
#: ``from_options`` keywords, plus ``millisecond_logs`` / ``log_stamps`` for run 0.
RECORDER_CASES: dict[str, dict] = {
    "step_s=1.0": {"step_s": 1.0},
    "step_s=2.0": {"step_s": 2.0},
    "slip_max=20%": {"slip_max_pct": 20.0},
    "slip_max=5%": {"slip_max_pct": 5.0},
    "speed=108km/h": {"train_speed_kmh": 108.0},
    "speed=40km/h": {"train_speed_kmh": 40.0, "delta_v_kmh": 5.0, "delta_v_spread_kmh": 0.5},
    "adcs=999.5Hz": {"adcs_rate_hz": 999.5},
    "adcs=1000.5Hz": {"adcs_rate_hz": 1000.5},
    "gps=5Hz": {"gps_rate_hz": 5.0},
    "force=900N": {"normal_force_n": 900.0},
    "ms stamps: counters only": {"millisecond_logs": ("counters.log",)},
    "ms stamps: tacho only": {"millisecond_logs": ("tacho.log",)},
    "ms stamps: counters and tacho": {"millisecond_logs": ("counters.log", "tacho.log")},
    "sampling jitter: every log": {"log_stamps": dict.fromkeys(
        ("adcs.log", "counters.log", "tacho.log", "wissel.gpslog"), "sampling_jitter")},
    "sampling counters, stamp-jitter tacho": {"log_stamps": {
        "counters.log": "sampling_jitter", "tacho.log": "stamp_jitter"}},
    "stamp-jitter counters, sampling tacho": {"log_stamps": {
        "counters.log": "stamp_jitter", "tacho.log": "sampling_jitter"}},
    # a logger that reads its clock late, up to 0.8 of a period (single steps of 0.2 to
    # 1.8 periods): found by a recorder written independently of this simulator
    "late reads: counters and tacho": {"log_stamps": {
        "counters.log": "late_reads", "tacho.log": "late_reads"}},
    "late-read counters, sampling tacho": {"log_stamps": {
        "counters.log": "late_reads", "tacho.log": "sampling_jitter"}},
}

#: Per-run recorder settings of the ``everything`` case (run index -> settings).
_EVERYTHING_RUNS = (
    {"step_s": 1.0, "train_speed_kmh": 108.0, "delta_v_kmh": 21.6, "delta_v_spread_kmh": 0.0,
     "adcs_rate_hz": 1000.5, "gps_rate_hz": 5.0, "normal_force_n": 900.0},
    {"step_s": 2.0, "train_speed_kmh": 60.0, "delta_v_kmh": 4.0, "delta_v_spread_kmh": 0.5,
     "adcs_rate_hz": 999.5, "gps_rate_hz": 10.0, "normal_force_n": 1200.0},
)


def case_names() -> list[str]:
    """Every case: ``reality:<name>``, ``recorder:<name>``, ``everything``."""
    return ([f"reality:{n}" for n in Realities.names()]
            + [f"recorder:{n}" for n in RECORDER_CASES] + ["everything"])


def robustness_config(case: str, seed: int = 3, duration_s: float = 100.0) -> SimConfig:
    """The simulator configuration of one case of the matrix.

    Parameters
    ----------
    case : str
        One of :func:`case_names`.
    seed : int
    duration_s : float
        Length of each run [s]: one run per case, two for ``everything`` (one per
        entry of its per-run settings).

    Returns
    -------
    SimConfig
    """
    kind, _, name = case.partition(":")
    if kind == "reality":
        video = name in ("dropped_frames", "missing_avi_segment", "unreadable_avi_segment",
                         "missing_optional_files")
        return SimConfig.from_options(seed=seed, nights=1, runs_per_night=1,
                                      duration_s=duration_s, realities=name, video=video)
    if kind == "recorder":
        if name not in RECORDER_CASES:
            raise ValueError(f"Invalid recorder case {name!r}. Allowed values are "
                             f"{sorted(RECORDER_CASES)}.")
        opts = dict(RECORDER_CASES[name])
        per_log = {k: opts.pop(k) for k in ("millisecond_logs", "log_stamps") if k in opts}
        cfg = SimConfig.from_options(seed=seed, nights=1, runs_per_night=1,
                                     duration_s=duration_s, realities=",".join(PHYSICAL),
                                     video=False, **opts)
        if per_log:
            night = dataclasses.replace(cfg.nights[0],
                                        **{k: {0: v} for k, v in per_log.items()})
            cfg = dataclasses.replace(cfg, nights=(night,))
        return cfg
    if case == "everything":
        cfg = SimConfig.from_options(seed=seed, nights=1, runs_per_night=len(_EVERYTHING_RUNS),
                                     duration_s=duration_s, realities="all", video=True)
        night = dataclasses.replace(cfg.nights[0], run_recorders=dict(enumerate(
            _EVERYTHING_RUNS)))
        return dataclasses.replace(cfg, nights=(night,))
    raise ValueError(f"Invalid robustness case {case!r}. Allowed values are {case_names()}.")
