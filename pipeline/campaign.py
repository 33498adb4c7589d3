"""The reduction over all runs of a campaign: run results -> :class:`CampaignResult`.

Everything the campaign outputs show is computed here once, from the
:class:`~trispec.pipeline.results.RunResult` of every run (fresh or stored): the
classifier table, the runs table, the statistics of thesis 5.4.7 and the
representative curves (Tables 5.4, 5.5) for the campaign and for each night.  The
writers in ``reports/`` only format these.  The rheology table is added by the
campaign sequence (``trispec.process``) once the curve samples can be loaded.

A valid row without a friction class (``low``/``medium``/``high``) would stop the
statistics of the whole campaign (:func:`trispec.pipeline.stats.class_table` refuses
it) and with them every campaign output.  :func:`trispec.pipeline.cycles.cut_cycles`
never makes one (such a cycle is ``half_slip_unmeasured``), but a stored record of an
older version or another producer may hold one: :func:`demote_classless` turns it into
an invalid row with that reason, and says so loudly (a warning naming the curve ids,
on the console and in the run's ``warnings`` of ``runs.csv``); never a silent change.
"""

from __future__ import annotations

import copy
import dataclasses
import warnings
from pathlib import Path

import pandas as pd

from ..ingest.campaign import Campaign
from .config import Config
from .kde import KDEInputError
from .representative import representative_curves
from .results import CampaignResult, Statistics, classifier_frame, runs_frame
from .reasons import REASONS, check_reason
from .stats import CLASSES, class_shares, class_table, cof_histogram, is_true

#: The reason a valid row without a friction class is demoted to (:func:`demote_classless`).
CLASSLESS_REASON = check_reason("half_slip_unmeasured")


def _has_class(row: dict) -> bool:
    v = row.get("friction_class")
    return isinstance(v, str) and v.strip().lower() in CLASSES


def demote_classless(runs: list, notify=None) -> list:
    """The run results with every valid row that has no friction class made invalid.

    Such a row (``friction_class`` empty, NaN or unknown, e.g. ``cof_half_slip`` NaN)
    is ``valid = False`` with reason :data:`CLASSLESS_REASON` afterwards, and a warning
    naming its curve ids is issued with ``notify`` and appended to the run's
    ``warnings`` (``runs.csv``, ``provenance.json``, the report).  The results given
    are not changed: a run with such rows is replaced by a copy.

    Parameters
    ----------
    runs : list of RunResult
    notify : callable, optional
        ``notify(message)``; by default :func:`warnings.warn`.

    Returns
    -------
    list of RunResult
    """
    notify = notify or (lambda msg: warnings.warn(msg, stacklevel=3))
    order = tuple(REASONS)
    out = []
    for res in runs:  # per run, then per row of the few bad ones
        bad = [i for i, row in enumerate(res.rows)
               if is_true(row.get("valid")) and not _has_class(row)]
        if not bad:
            out.append(res)
            continue
        rows = list(res.rows)
        ids = []
        for i in bad:
            row = dict(rows[i])
            codes = [c for c in str(row.get("reject_reason") or "").split(";") if c]
            codes.append(CLASSLESS_REASON)
            row["valid"] = False
            row["reject_reason"] = ";".join([c for c in order if c in codes]
                                            + [c for c in codes if c not in order])
            row["friction_class"] = ""
            rows[i] = row
            ids.append(str(row.get("curve_id", f"{res.run_id}/row {i + 1}")))
        msg = (f"{len(ids)} curve(s) marked valid without a friction class (no "
               f"cof_half_slip): {', '.join(ids)}; made invalid ({CLASSLESS_REASON}) so that "
               "the campaign statistics can be computed; process the run again with this "
               "version (--force)")
        notify(f"{res.run_id}: {msg}")
        out.append(dataclasses.replace(res, rows=rows, warnings=[*res.warnings, msg]))
    return out


def statistics(classifier: pd.DataFrame, cfg: Config | None = None) -> Statistics:
    """The statistics of one set of classifier rows (thesis 5.4.7).

    Representative curves that cannot be found (too few curves, a degenerate
    density) give empty tables, as a report of a short campaign expects.
    """
    cfg = cfg or Config()
    try:
        kp, fits = representative_curves(classifier, group_nights=True,
                                         config=cfg.representative)
    except (KDEInputError, ValueError, KeyError):
        kp, fits = pd.DataFrame(), pd.DataFrame()
    return Statistics(class_table(classifier), cof_histogram(classifier),
                      class_shares(classifier), kp, fits)


def reduce(campaign: Campaign, runs: list, cfg: Config, out_dir: Path,
           processed: list | None = None, notify=None) -> CampaignResult:
    """Reduce the run results of a campaign into a :class:`CampaignResult`.

    Parameters
    ----------
    campaign : Campaign
    runs : list of RunResult
        In campaign order.
    cfg : Config
    out_dir : Path
    processed : list of str, optional
        Run ids processed in this invocation.
    notify : callable, optional
        ``notify(message)`` for the warnings of :func:`demote_classless` (by default
        :func:`warnings.warn`).

    Returns
    -------
    CampaignResult
        With ``classifier``, ``runs_table``, ``statistics`` and ``night_statistics``
        filled (``rheology`` is left to the caller).  Its ``runs`` are ``runs`` after
        :func:`demote_classless`.
    """
    runs = demote_classless(list(runs), notify)
    classifier = classifier_frame([row for r in runs for row in r.rows])
    res = CampaignResult(campaign, Path(out_dir), list(runs), cfg, list(processed or []),
                         classifier=classifier, runs_table=runs_frame(runs),
                         statistics=statistics(classifier, cfg))
    nights = sorted(set(classifier["night"].astype(str))) if len(classifier) else []
    for night in nights:
        mask = (classifier["night"].astype(str) == night).to_numpy()
        if mask.all():   # one night: its statistics are the campaign's (same rows)
            res.night_statistics[night] = copy.deepcopy(res.statistics)
            continue
        res.night_statistics[night] = statistics(classifier[mask], cfg)
    return res
