"""The typed results that cross from pipeline/ to reports/ (architecture.md).

:class:`RunResult` is what one run gives (``pipeline/run.py``), :class:`CampaignResult`
the reduction over all runs (``pipeline/campaign.py``): the classifier table, the runs
table, the statistics and representative curves (computed once), the rheology table.
Reports write files from these objects and read nothing back.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pandas as pd

from .. import __version__
from ..ingest.campaign import Campaign
from .config import Config
from .stats import is_true
from .sync import time_base_summary


@dataclasses.dataclass
class CurveData:
    """The filtered, decimated samples of one cycle (for the TSV and pictures)."""

    slip_pct: np.ndarray
    cof: np.ndarray
    n_traction: int


@dataclasses.dataclass
class RunResult:
    """Result of one run: classifier rows, curve samples and what happened.

    Attributes
    ----------
    night, run : str
    status : {'ok', 'failed'}
    error : str
        Empty when ok; otherwise "file, line N: what is wrong".
    rows : list of dict
        One classifier.csv row per detected cycle.
    curves : dict of int to CurveData
        Decimated samples per cycle number.
    log_issues : dict of str to str
        Per log file, the summary of refused lines.
    notes : list of str
        Clean-up steps taken (sync notes).
    metadata : dict
        ``calibration`` (merged, as a dict) and ``run_toml`` (operator settings).
    time_base : dict of str to dict
        Per counter log, how its sample times were decided and the evidence
        (:class:`trispec.pipeline.sync.TimeBase` as a dict).
    warnings : list of str
        What looks wrong in the run (:func:`trispec.pipeline.diagnose.run_warnings`):
        stamps unlike a known recorder, one reason rejecting an unusual share of cycles.
    signals : dict
        The synchronised signals decimated to ``Config.signals_hz`` for exports:
        ``utc_ns``, ``v_train_ms``, ``v_wheel_ms``, ``v_cor_ms``, ``slip_pct``,
        ``fx_n`` (zero-drift corrected), ``fy_n``, ``fz_n``, ``cof``, ``distance_m``,
        ``wheel_down`` (bool); and ``gps``: the accepted fixes (``utc_ns``,
        ``rd_x_m``, ``rd_y_m``, ``lat``, ``lon``, ``fix``).
    """

    night: str
    run: str
    status: str
    error: str = ""
    rows: list = dataclasses.field(default_factory=list)
    curves: dict = dataclasses.field(default_factory=dict)
    log_issues: dict = dataclasses.field(default_factory=dict)
    notes: list = dataclasses.field(default_factory=list)
    metadata: dict = dataclasses.field(default_factory=dict)
    signals: dict = dataclasses.field(default_factory=dict)
    cached: bool = False
    time_base: dict = dataclasses.field(default_factory=dict)
    warnings: list = dataclasses.field(default_factory=list)

    @property
    def run_id(self) -> str:
        """``<night>/<run>``."""
        return f"{self.night}/{self.run}"


@dataclasses.dataclass
class Statistics:
    """The campaign statistics of thesis 5.4.7 for one set of curves.

    Attributes
    ----------
    class_table : pandas.DataFrame
        Table 5.3 (:func:`trispec.pipeline.stats.class_table`).
    cof_histogram : pandas.DataFrame
        Fig. 5.24 bins (:func:`trispec.pipeline.stats.cof_histogram`).
    class_shares : pandas.DataFrame
        Fig. 5.25 shares per night (:func:`trispec.pipeline.stats.class_shares`).
    representative_keypoints, representative_fits : pandas.DataFrame
        Tables 5.4 and 5.5 (:func:`trispec.pipeline.representative.representative_curves`;
        empty where too few curves).
    """

    class_table: pd.DataFrame
    cof_histogram: pd.DataFrame
    class_shares: pd.DataFrame
    representative_keypoints: pd.DataFrame
    representative_fits: pd.DataFrame


@dataclasses.dataclass
class CampaignResult:
    """All run results of a campaign, reduced (:func:`trispec.pipeline.campaign.reduce`).

    Attributes
    ----------
    campaign : Campaign
    out_dir : Path
        Where the outputs go.
    runs : list of RunResult
        Every run with a result (fresh or stored), in campaign order.
    config : Config
    processed : list of str
        Run ids processed in this invocation (the others came from their records).
    classifier : pandas.DataFrame
        ``classifier.csv`` (:func:`classifier_frame` of all rows).
    runs_table : pandas.DataFrame
        ``runs.csv`` (:func:`runs_frame`).
    statistics : Statistics
        Of the whole campaign.
    night_statistics : dict of str to Statistics
        Per night (the report's night pages).
    rheology : pandas.DataFrame or None
        ``rheology.csv`` when the rheology stage ran.
    predictions : pandas.DataFrame or None
        ``predictions.csv`` (:func:`trispec.pipeline.predictions.predictions_table`).
    """

    campaign: Campaign
    out_dir: Path
    runs: list
    config: Config
    processed: list = dataclasses.field(default_factory=list)
    classifier: pd.DataFrame | None = None
    runs_table: pd.DataFrame | None = None
    statistics: Statistics | None = None
    night_statistics: dict = dataclasses.field(default_factory=dict)
    rheology: pd.DataFrame | None = None
    predictions: pd.DataFrame | None = None

    @property
    def failed(self) -> list:
        """Failed run results."""
        return [r for r in self.runs if r.status != "ok"]


#: The required columns of the contract, in the order they are written.
REQUIRED_COLUMNS = (
    "curve_id", "night", "run", "start_utc", "stop_utc", "duration_s", "lat", "lon",
    "distance_m", "train_speed_kmh",
    "frame1_start", "frame1_stop", "frame2_start", "frame2_stop", "frame3_start",
    "frame3_stop", "slip_max_pct", "cof_half_slip", "friction_class", "valid",
    "reject_reason", "fit_a", "fit_b", "fit_c", "cof_max", "slip_at_cof_max", "cof_09max",
    "slip_at_cof_09max", "cof_15", "slope_15", "initial_slope",
)

_INT_COLUMNS = ("frame1_start", "frame1_stop", "frame2_start", "frame2_stop", "frame3_start",
                "frame3_stop", "seq", "fit_iterations", "fit_n_points")
_COMPASS = ("N", "NE", "E", "SE", "S", "SW", "W", "NW")
#: Largest difference [deg] between two run headings taken for the same direction.
HEADING_MATCH_DEG = 45.0


def _blank(v) -> bool:
    return v is None or (isinstance(v, float) and np.isnan(v)) or str(v).strip() in ("", "nan")


def night_track(night: str) -> str:
    """The track named by a night folder: ``2008-10-14_hoekselijn`` -> ``hoekselijn``.

    The campaign names nights ``<date>_<track>`` (trispec-format.md); a name without
    the date prefix is taken as it is, a bare date gives ``""``.
    """
    import re

    rest = re.sub(r"^\d{4}-?\d{2}-?\d{2}(?:[T_ -]?\d{4,6})?[_ -]*", "", str(night))
    return rest.strip()


def _heading(df: pd.DataFrame) -> float:
    """Heading [deg from north] of a run from the RD positions of its first and last
    located cycle (RD x east, y north); NaN when under 50 m apart or unlocated.
    """
    if "rd_x_m" not in df or "rd_y_m" not in df:
        return float("nan")
    x = pd.to_numeric(df["rd_x_m"], errors="coerce").to_numpy(float)
    y = pd.to_numeric(df["rd_y_m"], errors="coerce").to_numpy(float)
    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < 2:
        return float("nan")
    dx, dy = x[ok][-1] - x[ok][0], y[ok][-1] - y[ok][0]
    if np.hypot(dx, dy) < 50.0:
        return float("nan")
    return float(np.degrees(np.arctan2(dx, dy)) % 360.0)


def _fill_track_direction(df: pd.DataFrame) -> pd.DataFrame:
    """Fill ``track``/``direction`` of runs without ``run.toml`` (and say from where).

    ``track``: the run's ``run.toml``; else the one track that the other runs of the
    night name in theirs; else the track in the night name (:func:`night_track`).
    ``direction``: the run's ``run.toml``; else from the GPS heading of the run
    (:func:`_heading`): the direction of a run of the same night and track whose
    heading is within :data:`HEADING_MATCH_DEG`, the reverse of one (``A -> B``
    becomes ``B -> A``) heading the other way, or else the compass heading
    (``heading SW (232 deg)``).  ``track_source`` and ``direction_source`` say which
    (``run.toml``, ``night``, ``night name``, ``GPS heading``; empty when unknown).
    """
    for col in ("track", "direction"):
        if col not in df.columns:
            df[col] = ""
    df["track"] = ["" if _blank(v) else str(v) for v in df["track"]]
    df["direction"] = ["" if _blank(v) else str(v) for v in df["direction"]]
    df["track_source"] = np.where(df["track"] != "", "run.toml", "")
    df["direction_source"] = np.where(df["direction"] != "", "run.toml", "")
    keys = list(dict.fromkeys(zip(df["night"].astype(str), df["run"].astype(str), strict=True)))
    idx = {k: np.flatnonzero((df["night"].astype(str) == k[0]).to_numpy()
                             & (df["run"].astype(str) == k[1]).to_numpy()) for k in keys}
    known = {}  # run -> (track, direction, heading) from run.toml
    for k in keys:
        sub = df.iloc[idx[k]]
        if (sub["direction"] != "").all() and (sub["track"] != "").all():
            known[k] = (sub["track"].iloc[0], sub["direction"].iloc[0], _heading(sub))
    for k in keys:
        rows = idx[k]
        sub = df.iloc[rows]
        if (sub["track"] == "").all():
            tracks = {v[0] for kk, v in known.items() if kk[0] == k[0]}
            if len(tracks) == 1:
                df.iloc[rows, df.columns.get_loc("track")] = tracks.pop()
                df.iloc[rows, df.columns.get_loc("track_source")] = "night"
            elif night_track(k[0]):
                df.iloc[rows, df.columns.get_loc("track")] = night_track(k[0])
                df.iloc[rows, df.columns.get_loc("track_source")] = "night name"
        if (sub["direction"] == "").all():
            h = _heading(sub)
            if not np.isfinite(h):
                continue
            track = df.iloc[rows[0], df.columns.get_loc("track")]
            text = f"heading {_COMPASS[int(((h + 22.5) % 360) // 45)]} ({h:.0f} deg)"
            for kk, (t, d, hk) in sorted(known.items()):
                if kk[0] != k[0] or t != track or not np.isfinite(hk):
                    continue
                diff = abs((h - hk + 180.0) % 360.0 - 180.0)
                if diff <= HEADING_MATCH_DEG:
                    text = d
                    break
                if diff >= 180.0 - HEADING_MATCH_DEG and d.count("->") == 1:
                    a, b = (x.strip() for x in d.split("->"))
                    text = f"{b} -> {a}"
                    break
            df.iloc[rows, df.columns.get_loc("direction")] = text
            df.iloc[rows, df.columns.get_loc("direction_source")] = "GPS heading"
    return df


def classifier_frame(rows: list[dict]) -> pd.DataFrame:
    """The classifier table: required columns first, then the extra ones.

    Besides the rows as the runs gave them:

    * ``measured_class``: the class of ``cof_half_slip`` for every cycle (valid or
      not), and ``friction_class`` emptied for invalid cycles, so that grouping by
      ``friction_class`` counts valid curves only;
    * integer columns (frames, ``seq``, ``fit_iterations``, ``fit_n_points``) as
      nullable integers;
    * ``track``/``direction`` of runs without ``run.toml`` filled from the night and
      the GPS heading, with ``track_source``/``direction_source``
      (:func:`_fill_track_direction`), so a night is not split in two by one run
      without operator settings.
    """
    df = pd.DataFrame(rows)
    for col in REQUIRED_COLUMNS + ("seq",):   # also a campaign without any cycle
        if col not in df.columns:
            df[col] = np.nan
    if "measured_class" not in df.columns:
        df["measured_class"] = ["" if _blank(v) else str(v) for v in df["friction_class"]]
    valid = np.array([is_true(v) for v in df["valid"]], dtype=bool)
    df["friction_class"] = np.where(valid, ["" if _blank(v) else str(v)
                                            for v in df["friction_class"]], "")
    if len(df):
        df = _fill_track_direction(df)
    # extra columns in name order: the same table whatever order the runs came in
    extra = sorted(c for c in df.columns if c not in REQUIRED_COLUMNS)
    df = df[list(REQUIRED_COLUMNS) + extra]
    for col in _INT_COLUMNS:
        if col in df.columns:
            df[col] = pd.array(pd.to_numeric(df[col], errors="coerce").round(), dtype="Int64")
    if len(df):
        df = df.sort_values("curve_id", kind="stable").reset_index(drop=True)
    return df


def runs_frame(runs) -> pd.DataFrame:
    """One row per run (``runs.csv``): status, error, cycle counts, warnings, time base,
    refused lines per log, notes.  ``runs``: the :class:`RunResult` list.
    """
    rows = []
    for r in runs:
        n_valid = sum(is_true(x.get("valid")) for x in r.rows)
        rows.append({"night": r.night, "run": r.run, "status": r.status, "error": r.error,
                     "n_cycles": len(r.rows), "n_valid": n_valid,
                     "log_issues": "; ".join(f"{k}: {v}" for k, v in sorted(r.log_issues.items())),
                     "warnings": " | ".join(r.warnings),
                     "time_base": " | ".join(time_base_summary(tb) for tb in
                                             r.time_base.values()),
                     "notes": " | ".join(n for n in r.notes if "\n" not in n)})
    return pd.DataFrame(rows, columns=["night", "run", "status", "error", "n_cycles", "n_valid",
                                       "warnings", "time_base", "log_issues", "notes"])


def config_digest(config) -> str:
    """Short digest (12 hex digits of SHA-256) of a configuration: the same in
    ``provenance.json`` and in the report footer, so a page names its settings.
    """
    import hashlib

    text = json.dumps(config.as_dict(), indent=1, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def provenance(result: CampaignResult) -> dict:
    """What made these outputs: software version, configuration (and its digest, shown
    on every report page), the UTC span of the data, inputs.
    """
    span = []
    df = result.classifier
    if df is not None and len(df) and "start_utc" in df:
        t = pd.to_datetime(df["start_utc"], utc=True, errors="coerce").dropna()
        if len(t):
            span = [t.min().strftime("%Y-%m-%dT%H:%M:%SZ"),
                    t.max().strftime("%Y-%m-%dT%H:%M:%SZ")]
    return {
        "software": "trispec-process",
        "version": __version__,
        "campaign": result.campaign.root.name,
        "config": result.config.as_dict(),
        "config_digest": config_digest(result.config),
        "data_utc": span,
        "runs": [{"run_id": r.run_id, "status": r.status, "error": r.error,
                  "log_issues": r.log_issues, "warnings": r.warnings,
                  "time_base": r.time_base,
                  "calibration": r.metadata.get("calibration")} for r in result.runs],
    }


def provenance_json(result: CampaignResult) -> str:
    """:func:`provenance` as indented JSON."""
    return json.dumps(provenance(result), indent=2, default=str)
