"""The fixed sequence of a campaign run (like pvlib's ``ModelChain.run_model``).

:func:`process_campaign`: manifest -> runs through the executor -> per-run writers ->
record -> campaign reduction -> rheology -> campaign writers.  Each step is a function
of the layer below; this module only orders them and owns OUT's bookkeeping
(:mod:`trispec.manifest`).
"""

from __future__ import annotations

import shutil
import threading
import warnings
from pathlib import Path

from . import manifest as manifest_mod
from .ingest.calibration import CalibrationError, load_calibration
from .ingest.campaign import discover_campaign
from .ingest.curves import read_curve_tsv
from .pipeline.campaign import reduce
from .pipeline.config import Config
from .pipeline.executor import execute, mapper
from .pipeline.predictions import predictions_table
from .pipeline.results import CampaignResult
from .pipeline.rheology import rheology_table
from .reports.pictures import CurvePainter
from .reports.predictions import predictions_html, predictions_kml_layer, write_predictions_csv
from .reports.report_html import write_report
from .reports.rheology_table import write_rheology_table
from .reports.statistics_tables import STATISTICS_FILES
from .reports.writer import check_skip, write_outputs, write_run_outputs


#: top-level outputs of OUT besides the per-run folders (output contract B)
_TOP_LEVEL = ("manifest.json", "classifier.csv", "classifier.csvt", "runs.csv",
              "provenance.json", "campaign.kml", "campaign_layers.kml", "campaign.kmz", "rheology.csv",
              "predictions.csv", "report", "spectral", "spectral_friction.csv",
              "spectral.kmz", "spectral_model.json", *STATISTICS_FILES)
_TOP_LEVEL_SUFFIXES = (".csv", ".kml", ".kmz", ".json")


def _check_out_dir(campaign, out_dir: Path) -> None:
    """Refuse a layout in which an output path could be, contain or lie in the campaign.

    OUT inside the campaign is refused outright.  The campaign inside OUT is allowed
    only when no output path -- ``OUT/<night>``, ``OUT/<night>/<run>`` of every run,
    ``OUT/report``, the top-level files (or any ``OUT/*.csv|kml|kmz|json``) -- is, contains
    or lies inside it: otherwise a night named like the campaign folder would put a
    run's outputs into the raw data, and redoing that run would delete raw files.
    Symbolic links are resolved.  Raises ``ValueError`` naming both paths (the CLI
    exits 2).
    """
    campaign_root = campaign.root
    c, o = campaign_root.resolve(), out_dir.resolve()
    if o == c or c in o.parents:
        raise ValueError(f"output directory {out_dir} lies inside the campaign {campaign_root}; "
                         "the raw campaign is never written to: choose another -o")
    paths = [out_dir / name for name in _TOP_LEVEL]
    for spec in campaign.runs:
        paths += [out_dir / spec.night, out_dir / spec.night / spec.run]
    if o in c.parents and c.relative_to(o).parts[0].endswith(_TOP_LEVEL_SUFFIXES):
        paths.append(out_dir / c.relative_to(o).parts[0])  # an output-file-like name
    for path in dict.fromkeys(paths):
        p = path.resolve()
        if p == c or p in c.parents or c in p.parents:
            raise ValueError(
                f"output path {path} (resolves to {p}) would be, contain or lie inside the "
                f"campaign {campaign_root} (resolves to {c}); the raw campaign is never "
                "written to or deleted: choose an -o outside the campaign and not "
                "containing it under a night, report or output-file name")


def process_campaign(campaign_dir, out_dir, cfg: Config | None = None, *, nights=(),
                     workers: int = 1, progress=None, skip=frozenset(), force: bool = False,
                     scheduler=None, stage_progress=None, clip_mode: str = "lossless",
                     clip_cameras=(1,), notify=None) -> CampaignResult:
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
    clip_mode : {'lossless', 'overlay'}
        ``lossless`` (the default, as the CLI's ``--clips copy``): the recorded JPEG
        frames copied, the overlay as an ``.srt`` subtitle beside each clip;
        ``overlay``: the text burned into re-encoded frames.
    notify : callable, optional
        ``notify(message)`` for campaign-level warnings (directories of the campaign not
        followed, damaged records left out, a lost worker pool); by default they are
        issued with :func:`warnings.warn`.  The CLI prints them, quiet or not.

    Notes
    -----
    See :mod:`trispec.manifest`: a run whose inputs, calibration, configuration
    and software version are unchanged since the last invocation is not processed
    again; a killed invocation is finished by the next one, with the same outputs.
    """
    cfg = cfg or Config()
    skip = check_skip(skip)
    notify = notify or (lambda msg: warnings.warn(msg, stacklevel=3))
    campaign = discover_campaign(campaign_dir)
    for note in campaign.notes:  # a directory not followed: its runs are not lost silently
        notify(f"campaign: {note}")
    out_dir = Path(out_dir)
    _check_out_dir(campaign, out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with manifest_mod.locked(out_dir):
        manifest_mod.remove_stale_temporaries(out_dir, campaign.root)
        manifest = manifest_mod.Manifest(out_dir)
        manifest.start_invocation({"nights": list(nights), "force": force,
                                   "workers": workers, "scheduler": str(scheduler or "")})
        selected = {r.run_id for r in discover_campaign(campaign_dir, tuple(nights)).runs}
        if nights and not selected:
            known = sorted({s.night for s in campaign.runs})
            raise ValueError(f"--night {' '.join(nights)}: no night of the campaign "
                             f"matches; its nights are {', '.join(known) or 'none'}")

        run_outputs = {"skip": sorted(skip & {"pictures", "clips", "mcap"}),
                       "clip_mode": clip_mode, "clip_cameras": list(clip_cameras)}
        keys = _RunKeys(campaign.calibration, cfg, run_outputs,
                        background=workers <= 1 or bool(scheduler))
        todo = []
        for spec in campaign.runs:
            if spec.run_id not in selected:
                continue
            entry = manifest.entry(spec.run_id) or {}
            known = entry.get("inputs")
            if force or not entry.get("key"):
                # redone whatever its key (the key only goes into its manifest entry)
                keys.later(spec, known)
                todo.append(spec)
                continue
            key, _ = keys.now(spec, known)
            if not manifest.is_current(spec.run_id, key, out_dir, spec.night, spec.run):
                todo.append(spec)

        painter = CurvePainter() if "pictures" not in skip and todo else None
        started = manifest_mod._now()
        tasks = _HashedFirst([(spec, campaign.calibration, cfg) for spec in todo], keys)
        processed = []
        try:
            for res in execute(tasks, workers, scheduler):
                manifest_mod.remove_run_outputs(out_dir, res.night, res.run, campaign.root)
                write_run_outputs(out_dir, res, skip, stage_progress, campaign=campaign,
                                  painter=painter, clip_mode=clip_mode,
                                  clip_cameras=tuple(clip_cameras))
                manifest_mod.write_record(out_dir, res)
                key, hashes = keys.get(res.run_id)
                manifest.record_run(res.run_id, key, hashes, res.status, started)
                processed.append(res.run_id)
                if progress:
                    progress(res)
        finally:
            keys.close()

        # the campaign stage always works from the stored records of every run, fresh or
        # not: the same outputs whichever runs were redone, killed or skipped
        results = []
        for spec in campaign.runs:
            if manifest_mod.record_path(out_dir, spec.night, spec.run).is_file():
                try:
                    res = manifest_mod.load_record(out_dir, spec.night, spec.run)
                except (OSError, ValueError, KeyError, TypeError):
                    notify(f"{manifest_mod.record_path(out_dir, spec.night, spec.run)}:"
                           " damaged run record left out of the campaign outputs; "
                           "run again without --night to redo the run")
                    continue
                results.append(res)
                if progress and spec.run_id in selected and spec.run_id not in processed:
                    progress(res)
        result = reduce(campaign, results, cfg, out_dir, processed, notify=notify)
        # the rheology and the predictions come before the campaign writers: the KMZ
        # and the report show them
        if "rheology" not in skip:
            result.rheology = _rheology(out_dir, result, stage_progress, workers, scheduler,
                                        notify)
        result.predictions = _predictions(result, stage_progress)
        layers = ()
        if result.predictions is not None and len(result.predictions):
            layers = (predictions_kml_layer(result.predictions, result.classifier),)
        write_outputs(result, skip=skip, progress=stage_progress, extra_layers=layers)
        if result.rheology is not None:
            write_rheology_table(out_dir / "rheology.csv", result.rheology)
        else:  # a rheology table of other curves would mislead: a skipped output is absent
            (out_dir / "rheology.csv").unlink(missing_ok=True)
        if result.predictions is not None:
            write_predictions_csv(out_dir / "predictions.csv", result.predictions)
        else:
            (out_dir / "predictions.csv").unlink(missing_ok=True)
        if "report" not in skip:
            write_report(out_dir, result, progress=stage_progress,
                         extra_sections=_extra_sections(out_dir, result, notify))
        elif (out_dir / "report").is_dir():
            manifest_mod.guard_outside_campaign(out_dir / "report", campaign.root, "remove")
            shutil.rmtree(out_dir / "report")
        manifest.finish_invocation({"processed": processed,
                                    "failed": [r.run_id for r in result.failed]})
        return result


class _RunKeys:
    """The manifest keys (:func:`trispec.manifest.run_key`) of the runs of an invocation.

    :meth:`now` hashes a run's inputs at once (its key decides whether it is redone);
    :meth:`later` is for a run redone whatever its key, which is needed only for its
    manifest entry: with ``background`` its inputs are hashed on one thread while the
    runs before it are processed (the hashing runs without the GIL), else at once.
    :class:`_HashedFirst` hands a run to the executor only once its inputs are hashed,
    so the hash is always of the content before the run reads it (a file changed in
    between changes its ``ctime`` and the run is redone next time, as without the
    thread).  Not with a local process pool: its workers are forked while the thread
    could hold a lock (``fork`` of a multi-threaded process), so there the inputs are
    hashed up front.  :meth:`close` stops the thread at the next file or block (Ctrl-C
    does not wait for a run's videos to be hashed).
    """

    def __init__(self, calibration, cfg, outputs, background: bool = True):
        self._args = (calibration, cfg)
        self._outputs = outputs
        self._done, self._futures = {}, {}
        self._stop = threading.Event()
        self._pool = None
        if background:
            from concurrent.futures import ThreadPoolExecutor

            self._pool = ThreadPoolExecutor(1, thread_name_prefix="trispec-hash")

    def _key(self, spec, known):
        return manifest_mod.run_key(spec, *self._args, known, self._outputs, stop=self._stop)

    def now(self, spec, known):
        self._done[spec.run_id] = self._key(spec, known)
        return self._done[spec.run_id]

    def later(self, spec, known):
        if self._pool is None:
            self.now(spec, known)
        else:
            self._futures[spec.run_id] = self._pool.submit(self._key, spec, known)

    def get(self, run_id):
        """(key, hashes) of a run, waiting for its hashing."""
        if run_id not in self._done:
            self._done[run_id] = self._futures.pop(run_id).result()
        return self._done[run_id]

    def close(self):
        """Stop hashing (what is still hashed is not needed any more) and the thread."""
        self._stop.set()
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)


class _HashedFirst:
    """The executor's task list; iterating it waits for each run's input hashes
    (:class:`_RunKeys`) before handing the run out.
    """

    def __init__(self, tasks, keys: _RunKeys):
        self._tasks, self._keys = tasks, keys

    def __len__(self):
        return len(self._tasks)

    def __iter__(self):
        for t in self._tasks:
            self._keys.get(t[0].run_id)
            yield t


def _curve_loader(out_dir: Path):
    """``curve_id -> (slip_pct, cof)`` from the stored curve TSVs of OUT.

    The rheology stage needs the samples of curves of every run, also of runs that this
    invocation did not redo (their curves live only in their TSV files): this is the one
    place where OUT is read back, as the incremental design demands.
    """
    def load(curve_id):
        night, run, seq = str(curve_id).split("/")
        return read_curve_tsv(out_dir / night / run / "curves" / f"{int(seq):04d}.tsv")

    return load


def _predictions(result: CampaignResult, stage_progress):
    """``predictions.csv`` (thesis 5.4.2.1, 7.2.2, 7.3.2) from the measured fits, the
    representative curves and the rheology table when it was made; None without curves.
    """
    classifier = result.classifier
    if classifier is None or not len(classifier) or "valid" not in classifier:
        return None
    hook = stage_progress or (lambda *a: None)
    hook("predictions", 0, 1)
    try:
        calib = load_calibration(result.campaign.calibration)
    except CalibrationError:
        calib = None
    table = predictions_table(classifier, result.rheology,
                              result.statistics.representative_fits, calibration=calib)
    hook("predictions", 1, 1)
    return table


def _extra_sections(out_dir: Path, result: CampaignResult, notify) -> list:
    """Report sections of the other stages: the predictions for trains, and the friction
    predicted from the spectral cameras when ``trispec-process spectra predict`` has
    written it into OUT (its model file says which model and when)."""
    sections = []
    if result.predictions is not None:
        sections.append((None, predictions_html(result.predictions)))  # has its heading
    csv_path, model_path = out_dir / "spectral_friction.csv", out_dir / "spectral_model.json"
    if csv_path.is_file() and model_path.is_file():
        import json

        import pandas as pd

        from .reports.spectral import spectral_html

        try:
            pred = pd.read_csv(csv_path, dtype={"run": str, "night": str})
            doc = json.loads(model_path.read_text(encoding="utf-8"))
            sections.append((None, spectral_html(pred, doc.get("evaluation"),
                                                 doc.get("provenance"))))
        except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
            notify(f"{csv_path}: spectral predictions not shown in the report ({exc})")
    return sections


def _rheology(out_dir: Path, result: CampaignResult, stage_progress, workers: int = 1,
              scheduler=None, notify=None):
    """Invert the friction model for the representative and the low curves.

    Returns the ``rheology.csv`` table (:func:`trispec.pipeline.rheology.rheology_table`;
    None when there are no curves); the representative curves are the campaign's,
    computed once in the reduction.  The measuring-wheel contact comes from the
    campaign calibration (wheel and rail radii, steel); per-night gains do not change
    the geometry.  The per-curve fits run on the ``workers`` processes or the dask
    cluster the runs used; if those fail, the fits are done here (with a warning).
    """
    hook = stage_progress or (lambda *a: None)
    hook("rheology", 0, 1)
    try:
        calib = load_calibration(result.campaign.calibration)
    except CalibrationError:
        calib = None
    classifier = result.classifier
    table = None
    if len(classifier) and "valid" in classifier:
        kw = dict(representative_fits=result.statistics.representative_fits,
                  model=result.config.rheology.model,
                  min_slip_pct=result.config.rheology.min_slip_pct)
        load = _curve_loader(out_dir)
        try:
            with mapper(workers, scheduler) as pmap:
                table = rheology_table(classifier, load, calib, mapper=pmap, **kw)
        except Exception as exc:  # a lost worker or cluster: do the fits here instead
            if workers <= 1 and not scheduler:
                raise
            (notify or warnings.warn)(f"rheology: parallel fits failed ({exc!r}); "
                                      "fitting serially")
            table = rheology_table(classifier, load, calib, **kw)
    hook("rheology", 1, 1)
    return table
