"""Writes the outputs of a processed campaign (output contract B) into OUT.

Builds files from results and writes nothing else; every file goes through
``trispec.atomic`` so a killed process leaves no half-written file.

Per run (:func:`write_run_outputs`)::

    OUT/<night>/<run>/curves/<seq>.tsv     filtered cycle (contract B)
    OUT/<night>/<run>/curves/<seq>.png     curve picture (reports.pictures)  [pictures]
    OUT/<night>/<run>/clips/<seq>.avi      camera-1 clip (reports.clips)     [clips]
    OUT/<night>/<run>/clips/<seq>.srt      its subtitles: curve, class, live values
    OUT/<night>/<run>/<run>.mcap           signals, GPS, video, curve events [mcap]
                                           for Foxglove (reports.mcap_export)

Per campaign (:func:`write_outputs`)::

    OUT/classifier.csv (+ .csvt types)  OUT/runs.csv  OUT/provenance.json  statistics
    OUT/campaign.kmz                       a Placemark per valid curve, pictures, legend,
                                           and layers.kml (tracks, rejected cycles,
                                           predictions) linked (reports.kmz); packs the
                                           pictures only when they were written
    OUT/campaign.kml                       the same document, linking the files beside it
    OUT/campaign_layers.kml                the layers document for campaign.kml
    OUT/report/index.html, night_*.html    statistics report (reports.report_html)
    OUT/report/img/*.png                   its plots                          [report]

The names in brackets are those ``run --skip`` accepts (:data:`SKIPPABLE`); leaving
one out changes no other file, except those that link to it: the KMZ then packs no
pictures, and the links of the KMZ, KML and report and the path columns of
classifier.csv name only the files that were written (no dead link).  Progress:
any callable ``progress(stage, done, total)`` (:mod:`trispec.reports.progress`).
"""

from __future__ import annotations


import pandas as pd

from ..atomic import atomic_open, atomic_write_bytes, atomic_write_text
from ..pipeline.results import provenance_json
from .classifier import with_output_paths, write_classifier
from ..pipeline.stats import HIGH_LIMIT, LOW_LIMIT
from .csvsafe import neutralise
from .curves import write_curve_tsvs
from .kmz import write_kml_and_kmz
from .progress import null_progress, stage_iter
from .statistics_tables import write_statistics_tables


def write_run_outputs(out_dir, run_result, skip=frozenset(), progress=None, *,
                      campaign=None, painter=None, clip_mode="overlay",
                      clip_cameras=(1,)) -> None:
    """Write the per-run outputs: curve TSVs and, unless skipped, pictures, clips, MCAP.

    ``campaign`` (the :class:`~trispec.ingest.campaign.Campaign`) locates the raw
    video; without it no clips are written.
    """
    base = out_dir / run_result.night / run_result.run / "curves"
    rid = run_result.run_id
    # one folder check for all curves of the run; the progress hook still sees each curve
    write_curve_tsvs((base / f"{seq:04d}.tsv", cd.slip_pct, cd.cof) for seq, cd in
                     stage_iter(sorted(run_result.curves.items()), f"curves {rid}", progress))
    if "pictures" not in skip and run_result.rows:
        from .pictures import CurvePainter

        painter = painter or CurvePainter()
        hook = progress or null_progress
        n = len(run_result.rows)
        hook(f"pictures {rid}", 0, n)
        for i, row in enumerate(run_result.rows, 1):
            seq = int(row["seq"])
            atomic_write_bytes(base / f"{seq:04d}.png",
                               painter.png_bytes(row, run_result.curves.get(seq)))
            hook(f"pictures {rid}", i, n)
    spec = None
    if campaign is not None:
        spec = next((s for s in campaign.runs
                     if (s.night, s.run) == (run_result.night, run_result.run)), None)
    if "clips" not in skip and spec is not None and run_result.rows:
        from .clips import write_run_clips

        for cam in clip_cameras:
            write_run_clips(out_dir, spec.path, run_result.rows, night=run_result.night,
                            run=run_result.run, camera=cam, mode=clip_mode,
                            progress=progress, signals=run_result.signals)
    if "mcap" not in skip and run_result.status == "ok" and run_result.signals:
        from .mcap_export import write_run_mcap

        write_run_mcap(out_dir / run_result.night / run_result.run / f"{run_result.run}.mcap",
                       run_result, spec.path if spec is not None else None, progress=progress)


#: Outputs that ``run --skip`` may leave out.
SKIPPABLE = frozenset({"clips", "pictures", "mcap", "report", "rheology"})


def check_skip(values) -> frozenset:
    """The one check of ``--skip`` values: a frozenset of :data:`SKIPPABLE` names.

    ``values``: an iterable of names or a comma-separated string.  Raises
    ``ValueError`` naming the bad values and the allowed ones.
    """
    if isinstance(values, str):
        values = [s.strip() for s in values.split(",")]
    out = frozenset(s for s in values if s)
    bad = sorted(out - SKIPPABLE)
    if bad:
        raise ValueError(f"Invalid value(s) {bad} for --skip. Allowed values are "
                         f"{', '.join(sorted(SKIPPABLE))}.")
    return out


def write_outputs(result, skip=frozenset(), progress=None, *, extra_layers=()) -> pd.DataFrame:
    """The campaign-level outputs, from the reduced :class:`CampaignResult`.

    ``classifier.csv`` (+ ``classifier.csvt``), ``runs.csv``, ``campaign.kml``,
    ``campaign.kmz``, ``provenance.json`` and the statistics tables; returns the
    classifier table with the path columns
    (:func:`trispec.reports.classifier.with_output_paths`), which is also stored back
    into ``result.classifier`` so that the report links only to files that exist.
    The per-run files are written as each run finishes (:func:`write_run_outputs`),
    the rheology table and the report after this (``trispec.process``).

    Parameters
    ----------
    result : trispec.pipeline.results.CampaignResult
        Reduced (``trispec.pipeline.campaign.reduce``): its ``classifier``,
        ``runs_table`` and ``statistics`` are written as they are.
    skip : set of str
        Any subset of :data:`SKIPPABLE` (here only ``pictures`` matters: the KMZ then
        packs no pictures).
    progress : callable, optional
        Progress hook ``progress(stage, done, total)`` (see
        :mod:`trispec.reports.progress`), e.g. a
        :class:`~trispec.reports.progress.ProgressBar`.
    extra_layers : sequence of trispec.reports.kmz.KmlLayer
        Extra map folders of other stages, added to both ``campaign.kmz`` and
        ``campaign.kml``.
    """
    skip = check_skip(skip)
    out = result.out_dir
    hook = progress or null_progress
    hook("campaign tables", 0, 1)
    df = with_output_paths(result.classifier, out)
    result.classifier = df
    write_classifier(out / "classifier.csv", df)
    with atomic_open(out / "runs.csv", "w") as fh:
        neutralise(result.runs_table).to_csv(fh, index=False, lineterminator="\n")
    hook("campaign tables", 1, 1)
    tracks = {(r.night, r.run): r.signals["gps"] for r in result.runs
              if isinstance(r.signals, dict) and "gps" in r.signals}
    classes = getattr(result.config, "classes", None)
    limits = (classes.low, classes.high) if classes is not None else (LOW_LIMIT, HIGH_LIMIT)
    hook("campaign.kmz", 0, 2)
    # one build of the document for both files (the same bytes as write_kml + write_kmz)
    write_kml_and_kmz(out / "campaign.kml", out / "campaign.kmz", df, tracks,
                      picture_dir=None if "pictures" in skip else out, out_dir=out,
                      limits=limits, extra_layers=extra_layers,
                      progress=lambda: hook("campaign.kmz", 1, 2))
    hook("campaign.kmz", 2, 2)
    atomic_write_text(out / "provenance.json", provenance_json(result) + "\n")
    write_statistics_tables(out, result.statistics)
    return df
