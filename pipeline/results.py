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
                "frame3_stop", "seq")


def classifier_frame(rows: list[dict]) -> pd.DataFrame:
    """The classifier table: required columns first, then the extra ones."""
    df = pd.DataFrame(rows)
    for col in REQUIRED_COLUMNS + ("seq",):   # also a campaign without any cycle
        if col not in df.columns:
            df[col] = np.nan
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


def provenance(result: CampaignResult) -> dict:
    """What made these outputs: software version, configuration, inputs."""
    return {
        "software": "trispec-process",
        "version": __version__,
        "campaign": result.campaign.root.name,
        "config": result.config.as_dict(),
        "runs": [{"run_id": r.run_id, "status": r.status, "error": r.error,
                  "log_issues": r.log_issues, "warnings": r.warnings,
                  "time_base": r.time_base,
                  "calibration": r.metadata.get("calibration")} for r in result.runs],
    }


def provenance_json(result: CampaignResult) -> str:
    """:func:`provenance` as indented JSON."""
    return json.dumps(provenance(result), indent=2, default=str)
