"""The campaign runner: one run is the unit of work.

``process_run`` takes a run from its raw files to checked (and fitted) curves and
never raises: a broken run comes back as a failed :class:`RunResult` with the file,
line and what is wrong, so the other runs of the campaign still finish.
``run_campaign`` maps it over the runs (serially or on a local process pool) and
writes the outputs of the contract (part B) through ``trispec.reports``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import traceback
import warnings
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from .. import __version__
from ..ingest.calibration import CalibrationError, load_calibration
from ..ingest.campaign import Campaign, RunSpec, discover_campaign
from ..ingest.readers import LogError, MissingLogError, read_log
from .config import Config
from .cycles import cut_cycles
from .diagnose import run_warnings
from .sync import synchronise

#: Logs a run cannot do without.
REQUIRED_LOGS = ("adcs", "counters", "tacho")
#: Logs a run may lack (no positions / no frame numbers then).
OPTIONAL_LOGS = ("gps", "frames1", "frames2", "frames3")
_KIND = {"adcs": "adcs", "counters": "counters", "tacho": "tacho", "gps": "gps",
         "frames1": "frames", "frames2": "frames", "frames3": "frames"}


class RunError(Exception):
    """A run cannot be processed; the message names the file and line."""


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
    time_base: dict = dataclasses.field(default_factory=dict)
    warnings: list = dataclasses.field(default_factory=list)

    @property
    def run_id(self) -> str:
        """``<night>/<run>``."""
        return f"{self.night}/{self.run}"


def read_run_logs(spec: RunSpec, cfg: Config) -> tuple[dict, dict]:
    """Read every log of a run; returns (tables, issues).

    Raises
    ------
    RunError
        A required log is missing, has a bad header, or refuses more than
        ``cfg.max_bad_line_fraction`` of its lines.
    """
    logs, issues = {}, {}
    for key in REQUIRED_LOGS + OPTIONAL_LOGS:
        path = spec.log_path(key)
        try:
            tab = read_log(path, _KIND[key])
        except MissingLogError as exc:
            if key in REQUIRED_LOGS:
                raise RunError(f"{exc.path}: required log file not found") from None
            issues[path.name] = "absent"
            logs[key] = None
            continue
        except LogError as exc:
            if key in REQUIRED_LOGS:
                raise RunError(str(exc)) from None
            issues[path.name] = f"unusable: {exc}"
            logs[key] = None
            continue
        if tab.bad.count:
            issues[path.name] = tab.bad.summary()
        too_bad = tab.bad_fraction > cfg.max_bad_line_fraction or len(tab) < 2
        if too_bad:
            first = min(tab.bad.examples) if tab.bad.examples else None
            where = f", line {first[0]}" if first else ""
            msg = (f"{path}{where}: {tab.bad.count} of {tab.n_lines} lines refused "
                   f"({tab.bad.summary()})" if tab.bad.count else
                   f"{path}: fewer than two data lines")
            if key in REQUIRED_LOGS:
                raise RunError(msg)
            issues[path.name] = "ignored: " + msg
            logs[key] = None
            continue
        logs[key] = tab
    return logs, issues


def _run_toml(spec: RunSpec) -> dict:
    if spec.run_toml is None:
        return {}
    import tomllib

    try:
        with open(spec.run_toml, "rb") as fh:
            return tomllib.load(fh)
    except (tomllib.TOMLDecodeError, OSError, UnicodeDecodeError):
        return {"_error": "run.toml unreadable (metadata only, ignored)"}


def process_run(spec: RunSpec, campaign_calibration: Path, cfg: Config) -> RunResult:
    """Raw files of one run -> checked, fitted curves.  Never raises."""
    res = RunResult(spec.night, spec.run, "ok")
    try:
        calib = load_calibration(campaign_calibration, spec.night_calibration)
        cal = calib.as_dict()
        # sources relative to the campaign: outputs do not depend on where it is mounted
        root = Path(campaign_calibration).parent
        cal["sources"] = [os.path.relpath(p, root) for p in calib.sources]
        res.metadata["calibration"] = cal
        meta = _run_toml(spec)
        res.metadata["run_toml"] = meta
        logs, issues = read_run_logs(spec, cfg)
        res.log_issues = issues
        synced = synchronise(spec, logs, calib, cfg)
        res.notes = list(synced.notes)
        cycles = cut_cycles(synced, cfg)
        res.signals = export_signals(synced, logs.get("gps"), cfg)
        del logs
        _fit(cycles, cfg)
        res.time_base = {k: tb.as_dict() for k, tb in synced.time_base.items()}
        res.warnings = run_warnings([c.row for c in cycles], synced.time_base)
        step = max(1, int(cfg.tsv_decimation))
        for c in cycles:
            row = dict(c.row)
            row["track"] = str(meta.get("track", "")) if isinstance(meta, dict) else ""
            row["direction"] = str(meta.get("direction", "")) if isinstance(meta, dict) else ""
            res.rows.append(row)
            if len(c.slip_pct):
                tr = np.arange(0, c.n_traction, step)
                br = np.arange(c.n_traction, len(c.slip_pct), step)
                idx = np.concatenate([tr, br])
                res.curves[c.seq] = CurveData(c.slip_pct[idx], c.cof[idx], len(tr))
    except (CalibrationError, RunError, LogError) as exc:
        res.status, res.error = "failed", str(exc)
    except Exception as exc:  # a bug or an input we did not foresee: report, go on
        res.status = "failed"
        res.error = f"{spec.path}: unexpected {type(exc).__name__}: {exc}"
        res.notes.append(traceback.format_exc(limit=8))
    return res


def export_signals(synced, gps, cfg: Config) -> dict:
    """Decimated synchronised signals for the exports (see :class:`RunResult`)."""
    from .sync import rd_to_wgs84

    if synced.fx_zero_n is None or synced.wheel_down is None:
        raise ValueError("export_signals needs the Fx zero and wheel-down mask that "
                         "cut_cycles sets on the run: call cut_cycles first")
    step = max(1, int(round(cfg.fs_hz / cfg.signals_hz)))
    idx = np.arange(0, len(synced), step)
    fx = synced.fx_n - synced.fx_zero_n
    down = synced.wheel_down
    with np.errstate(invalid="ignore", divide="ignore"):
        cof = np.where(down, fx / synced.fz_n, np.nan)
    sig = {"utc_ns": synced.utc_ns(idx), "v_train_ms": synced.v_train_ms[idx],
           "v_wheel_ms": synced.v_wheel_ms[idx], "v_cor_ms": synced.v_cor_ms[idx],
           "slip_pct": synced.slip_pct[idx], "fx_n": fx[idx], "fy_n": synced.fy_n[idx],
           "fz_n": synced.fz_n[idx], "cof": cof[idx], "distance_m": synced.distance_m[idx],
           "wheel_down": down[idx]}
    if gps is not None and len(gps):
        ok = (gps.values["fix"] > 0) & np.isfinite(gps.values["rd_x_m"])
        lat, lon = rd_to_wgs84(gps.values["rd_x_m"][ok], gps.values["rd_y_m"][ok])
        order = np.argsort(gps.utc_ns[ok], kind="stable")
        sig["gps"] = {"utc_ns": gps.utc_ns[ok][order], "rd_x_m": gps.values["rd_x_m"][ok][order],
                      "rd_y_m": gps.values["rd_y_m"][ok][order], "lat": lat[order],
                      "lon": lon[order], "fix": gps.values["fix"][ok][order]}
    return sig


def _fit(cycles, cfg: Config) -> None:
    """Fit Eq. 5.2 and the key points into the rows of the valid cycles."""
    try:
        from .fit import fit_traction_curves
        from .keypoints import key_points
    except ImportError:  # fitting stage not installed in this build
        return
    valid = [c for c in cycles if c.valid and c.n_traction > 10]
    if not valid:
        return
    slips = [c.traction[0] for c in valid]
    cofs = [c.traction[1] for c in valid]
    fits = fit_traction_curves(slips, cofs, config=cfg)
    kp = key_points(fits["fit_a"].to_numpy(), fits["fit_b"].to_numpy(),
                    fits["fit_c"].to_numpy(),
                    slip_max_pct=np.array([c.row["slip_max_pct"] for c in valid]))
    for i, c in enumerate(valid):
        f = fits.iloc[i].to_dict()
        ok = bool(f.pop("fit_ok", True))
        reason = f.pop("fit_reason", "")
        c.row.update(f)
        if ok:
            c.row.update(kp.iloc[i].to_dict())
        else:
            c.reasons.append(reason or "fit_failed")
            c.row["valid"] = False
            c.row["reject_reason"] = ";".join(c.reasons)


@dataclasses.dataclass
class CampaignResult:
    """All run results of a campaign plus where the outputs went."""

    campaign: Campaign
    out_dir: Path
    runs: list
    config: Config
    processed: list = dataclasses.field(default_factory=list)

    @property
    def failed(self) -> list:
        """Failed run results."""
        return [r for r in self.runs if r.status != "ok"]


def _check_out_dir(campaign_root: Path, out_dir: Path) -> None:
    c, o = campaign_root.resolve(), out_dir.resolve()
    if o == c or c in o.parents:
        raise ValueError(f"output directory {out_dir} lies inside the campaign {campaign_root}; "
                         "the raw campaign is never written to: choose another -o")


def _execute(tasks, workers: int, scheduler: str | None):
    """Yield RunResults of ``tasks`` as they finish: here, on a local process pool, or
    on a dask.distributed cluster (``scheduler`` address).
    """
    if scheduler:
        try:
            from dask.distributed import Client, as_completed
        except ImportError as exc:  # pragma: no cover - dask is a declared dependency
            raise RuntimeError("--scheduler needs dask.distributed: pip install "
                               "'trispec-process[scale]'") from exc
        client = scheduler if hasattr(scheduler, "submit") else Client(scheduler)
        try:
            futures = [client.submit(process_run, *t, pure=False) for t in tasks]
            for fut in as_completed(futures):
                yield fut.result()
        finally:
            if client is not scheduler:
                client.close()
    elif workers > 1 and len(tasks) > 1:
        from concurrent.futures import as_completed as cf_completed

        with ProcessPoolExecutor(max_workers=workers) as pool:
            futs = [pool.submit(process_run, *t) for t in tasks]
            for fut in cf_completed(futs):
                yield fut.result()
    else:
        for t in tasks:
            yield process_run(*t)


def run_campaign(campaign_dir, out_dir, cfg: Config | None = None, *, nights=(),
                 workers: int = 1, progress=None, skip=frozenset(), force: bool = False,
                 scheduler=None, stage_progress=None, clip_mode: str = "overlay",
                 clip_cameras=(1,)) -> CampaignResult:
    """Process a campaign incrementally and write all outputs into ``out_dir``.

    Parameters
    ----------
    campaign_dir, out_dir : path-like
    cfg : Config, optional
    nights : tuple of str
        Night names or glob patterns to (re)process; the other nights keep their
        stored outputs and still count in the campaign outputs (when empty: all).
    workers : int
        Local processes for the per-run stage (1: in this process).
    progress : callable, optional
        Called with each finished :class:`RunResult` (fresh or stored).
    skip : set of str
        Outputs to leave out (``clips``, ``pictures``, ``mcap``, ``report``), see
        ``trispec.reports.writer.SKIPPABLE``.
    force : bool
        Redo every selected run even when its inputs are unchanged.
    scheduler : str or dask.distributed.Client, optional
        Send the per-run stage to this dask.distributed cluster; workers must see the
        campaign at the same path.  Results come back to this process, which writes
        every output (OUT need not be shared).
    stage_progress : callable, optional
        ``stage_progress(stage, done, total)`` for the writers' progress bars.

    Notes
    -----
    See :mod:`trispec.pipeline.batch`: a run whose inputs, calibration, configuration
    and software version are unchanged since the last invocation is not processed
    again; a killed invocation is finished by the next one, with the same outputs.
    """
    from ..reports.writer import SKIPPABLE, write_outputs, write_run_outputs
    from . import batch

    cfg = cfg or Config()
    skip = frozenset(skip)
    if skip - SKIPPABLE:
        raise ValueError(f"Invalid skip value(s) {sorted(skip - SKIPPABLE)}. Allowed values "
                         f"are {sorted(SKIPPABLE)}.")
    campaign = discover_campaign(campaign_dir)
    out_dir = Path(out_dir)
    _check_out_dir(campaign.root, out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    batch.remove_stale_temporaries(out_dir, campaign.root)
    manifest = batch.Manifest(out_dir)
    manifest.start_invocation({"nights": list(nights), "force": force,
                               "workers": workers, "scheduler": str(scheduler or "")})
    selected = {r.run_id for r in discover_campaign(campaign_dir, tuple(nights)).runs}

    run_outputs = {"skip": sorted(skip & {"pictures", "clips", "mcap"}),
                   "clip_mode": clip_mode, "clip_cameras": list(clip_cameras)}
    todo, keys = [], {}
    for spec in campaign.runs:
        if spec.run_id not in selected:
            continue
        known = (manifest.entry(spec.run_id) or {}).get("inputs")
        key, hashes = batch.run_key(spec, campaign.calibration, cfg, known, run_outputs)
        keys[spec.run_id] = (key, hashes)
        if force or not manifest.is_current(spec.run_id, key, out_dir, spec.night, spec.run):
            todo.append(spec)

    painter = None
    if "pictures" not in skip and todo:
        from ..reports.pictures import CurvePainter

        painter = CurvePainter()
    started = batch._now()
    tasks = [(spec, campaign.calibration, cfg) for spec in todo]
    processed = []
    for res in _execute(tasks, workers, scheduler):
        batch.remove_run_outputs(out_dir, res.night, res.run)
        write_run_outputs(out_dir, res, skip, stage_progress, campaign=campaign,
                          painter=painter, clip_mode=clip_mode,
                          clip_cameras=tuple(clip_cameras))
        batch.write_record(out_dir, res)
        key, hashes = keys[res.run_id]
        manifest.record_run(res.run_id, key, hashes, res.status, started)
        processed.append(res.run_id)
        if progress:
            progress(res)

    # the campaign stage always works from the stored records of every run, fresh or
    # not: the same outputs whichever runs were redone, killed or skipped
    results = []
    for spec in campaign.runs:
        if batch.record_path(out_dir, spec.night, spec.run).is_file():
            res = batch.load_record(out_dir, spec.night, spec.run)
            results.append(res)
            if progress and spec.run_id in selected and spec.run_id not in processed:
                progress(res)
    result = CampaignResult(campaign, out_dir, results, cfg, processed)
    df = write_outputs(result, skip=skip, progress=stage_progress)
    if "rheology" not in skip:
        _rheology(out_dir, df, campaign, stage_progress, workers, scheduler)
    else:  # a rheology table of other curves would mislead: a skipped output is absent
        (out_dir / "rheology.csv").unlink(missing_ok=True)
    if "report" not in skip:
        from ..reports.report_html import write_report
        from ..reports.writer import runs_frame

        write_report(out_dir, df, runs_frame(result), progress=stage_progress)
    elif (out_dir / "report").is_dir():
        import shutil

        shutil.rmtree(out_dir / "report")
    manifest.finish_invocation({"processed": processed,
                                "failed": [r.run_id for r in result.failed]})
    return result


@contextlib.contextmanager
def _mapper(workers: int, scheduler):
    """A ``map(func, tasks)`` over the run executor's resources: here, a local
    process pool, or a dask.distributed cluster (results in task order).
    """
    if scheduler:
        from dask.distributed import Client

        client = scheduler if hasattr(scheduler, "submit") else Client(scheduler)
        try:
            yield lambda func, tasks: client.gather(client.map(func, list(tasks), pure=False))
        finally:
            if client is not scheduler:
                client.close()
    elif workers > 1:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            def pmap(func, tasks):
                tasks = list(tasks)
                return list(pool.map(func, tasks,
                                     chunksize=max(1, len(tasks) // (4 * workers))))
            yield pmap
    else:
        yield None


def _rheology(out_dir: Path, classifier, campaign: Campaign, stage_progress,
              workers: int = 1, scheduler=None) -> None:
    """Invert the friction model for the representative and the low curves.

    Writes ``OUT/rheology.csv`` (``trispec.pipeline.rheology.rheology_stage``).  The
    measuring-wheel contact comes from the campaign calibration (wheel and rail radii,
    steel); per-night gains do not change the geometry.  The per-curve fits run on
    the ``workers`` processes or the dask cluster the runs used.  A failure here is
    reported in the file, never stops the campaign outputs.
    """
    from .rheology import rheology_stage

    hook = stage_progress or (lambda *a: None)
    hook("rheology", 0, 1)
    try:
        calib = load_calibration(campaign.calibration)
    except CalibrationError:
        calib = None
    if len(classifier) and "valid" in classifier:
        try:
            with _mapper(workers, scheduler) as mapper:
                rheology_stage(out_dir, classifier, None, calib, mapper=mapper)
        except Exception as exc:  # a lost worker or cluster: do the fits here instead
            if workers <= 1 and not scheduler:
                raise
            warnings.warn(f"rheology: parallel fits failed ({exc!r}); fitting serially",
                          stacklevel=2)
            rheology_stage(out_dir, classifier, None, calib)
    hook("rheology", 1, 1)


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
