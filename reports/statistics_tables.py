r"""CSV tables of the campaign statistics (thesis 5.4.7), next to ``classifier.csv``.

=============================  ==============================================
file                           content
=============================  ==============================================
``class_table.csv``            Table 5.3: count and percentage per class
``cof_histogram.csv``          Fig. 5.24: 50 bins of 0.01 of ``cof_half_slip``
``class_shares.csv``           Fig. 5.25: class shares per night (and track)
``representative_keypoints.csv``  Table 5.4: key points (mode, spread) per
                               representative curve, one row per key point
``representative_fits.csv``    Table 5.5: Eq. 5.2 ``a, b, c`` per representative
=============================  ==============================================

Comma separated, UTF-8, header line, ``\\n`` line ends, floats with 6 significant
digits; every file is written atomically (:mod:`trispec.atomic`).  This
module computes nothing itself: it writes the
:class:`~trispec.pipeline.results.Statistics` that
:func:`trispec.pipeline.campaign.statistics` computed once.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from ..atomic import atomic_open
from .csvsafe import neutralise

STATISTICS_FILES = (
    "class_table.csv", "cof_histogram.csv", "class_shares.csv",
    "representative_keypoints.csv", "representative_fits.csv",
)


def _write_csv(path: Path, df: pd.DataFrame) -> Path:
    with atomic_open(path, "w") as fh:
        neutralise(df).to_csv(fh, index=False, lineterminator="\n", float_format="%.6g")
    return path


def write_statistics_tables(out_dir, statistics) -> list[Path]:
    """Write the five statistics tables of a campaign into ``out_dir``.

    Parameters
    ----------
    out_dir : path-like
        Output folder (created if missing), normally the one of ``classifier.csv``.
    statistics : trispec.pipeline.results.Statistics
        The campaign's statistics (``trispec.pipeline.campaign.statistics``).

    Returns
    -------
    list of pathlib.Path
        The files written, in the order of :data:`STATISTICS_FILES`.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    tables = (statistics.class_table, statistics.cof_histogram, statistics.class_shares,
              statistics.representative_keypoints, statistics.representative_fits)
    return [_write_csv(out_dir / name, table)
            for name, table in zip(STATISTICS_FILES, tables, strict=True)]
