"""``rheology.csv``: the rheology of the layers of a campaign (thesis chapter 6).

One row per inverted curve (the representative curve of every class and every valid
low-friction curve), written by :func:`write_rheology_table` from the table that
:func:`trispec.pipeline.rheology.rheology_stage` builds.  Columns: ``kind``,
``curve_id``, ``friction_class``, ``representative``, ``speed_kmh``,
``normal_load_n``, ``model`` (bl / eyring / maxwell / none), ``reason`` (why that
model), ``rms`` (COF), ``bic``, ``n_points``, ``converged``, ``message``, then per
parameter its value, ``<name>_se`` (standard error) and ``<name>_status`` (fitted,
fixed, at_bound, not_identified, estimate).  SI units, except ``s_ep_pct`` [%] and
``inlet_temperature_c`` [degC]; values that a model does not have are empty.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from ..atomic import atomic_open
from .csvsafe import neutralise

#: Significant digits written for floats.
FLOAT_FORMAT = "%.6g"


def write_rheology_table(path, table: pd.DataFrame) -> Path:
    """Write ``rheology.csv`` atomically (comma separated, header, UTF-8, LF)."""
    path = Path(path)
    with atomic_open(path, "w") as fh:
        neutralise(table).to_csv(fh, index=False, lineterminator="\n",
                                 float_format=FLOAT_FORMAT)
    return path
