"""The reduction over all runs of a campaign: run results -> :class:`CampaignResult`.

Everything the campaign outputs show is computed here once, from the
:class:`~trispec.pipeline.results.RunResult` of every run (fresh or stored): the
classifier table, the runs table, the statistics of thesis 5.4.7 and the
representative curves (Tables 5.4, 5.5) for the campaign and for each night.  The
writers in ``reports/`` only format these.  The rheology table is added by the
campaign sequence (``trispec.process``) once the curve samples can be loaded.
"""

from __future__ import annotations

import copy
from pathlib import Path

import pandas as pd

from ..ingest.campaign import Campaign
from .config import Config
from .kde import KDEInputError
from .representative import representative_curves
from .results import CampaignResult, Statistics, classifier_frame, runs_frame
from .stats import class_shares, class_table, cof_histogram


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
           processed: list | None = None) -> CampaignResult:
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

    Returns
    -------
    CampaignResult
        With ``classifier``, ``runs_table``, ``statistics`` and ``night_statistics``
        filled (``rheology`` is left to the caller).
    """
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
