"""``classifier.csv`` (output contract B.1): one row per detected cycle.

Reading it back
---------------
``run`` is a folder name made of digits (``004512``); a CSV reader that guesses types
turns it into the integer 4512, which no longer names its folder.  Read it as text:

* pandas: ``pd.read_csv(path, dtype=CLASSIFIER_DTYPES)`` (or :func:`read_classifier`);
* GDAL / QGIS: the ``classifier.csvt`` sidecar written beside it gives the type of
  every column (GDAL's CSV driver reads it), so ``run`` stays a string there;
* Excel / LibreOffice: import with *Data > From Text/CSV* and set ``run`` to *Text*,
  or use ``run_path`` (``<night>/<run>``) or ``curve_id``, which cannot be read as
  numbers.

Classes: ``friction_class`` is empty for an invalid curve (a naive group-by then
counts only valid curves); ``measured_class`` is the class that the curve's
``cof_half_slip`` alone would give, for every cycle with a value (thesis Table 5.3
limits of the run's configuration).

Paths: ``picture_path``, ``tsv_path`` and ``clip_path`` are relative to OUT (forward
slashes) and empty when that file was not written (``--skip pictures``, ``--skip
clips``, a run without video): a link made from them never dangles.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pandas as pd

from ..atomic import atomic_open, atomic_write_text
from ..pipeline.results import REQUIRED_COLUMNS, classifier_frame  # noqa: F401 (re-export)
from ..pipeline.stats import valid_mask
from .csvsafe import neutralise

#: Decimals written per column (the rest as they come).
_DECIMALS = {
    "duration_s": 3, "lat": 7, "lon": 7, "distance_m": 2, "train_speed_kmh": 2,
    "train_speed_min_kmh": 2, "rd_x_m": 2, "rd_y_m": 2, "odometer_m": 2,
    "slip_max_pct": 3, "slip_min_pct": 3, "cof_half_slip": 5, "normal_force_n": 1,
    "fx_zero_n": 2, "fit_a": 5, "fit_b": 5, "fit_c": 5, "cof_max": 5, "slip_at_cof_max": 4,
    "cof_09max": 5, "slip_at_cof_09max": 4, "cof_15": 5, "slope_15": 6, "initial_slope": 5,
    "fit_a_se": 6, "fit_b_se": 6, "fit_c_se": 6, "fit_r2": 5, "fit_rms": 6,
}

#: Columns that are text whatever they hold (pass as ``dtype`` to ``pd.read_csv``).
TEXT_COLUMNS = ("curve_id", "night", "run", "run_path", "start_utc", "stop_utc",
                "friction_class", "measured_class", "reject_reason", "track", "direction",
                "track_source", "direction_source", "position_source", "fit_detail",
                "picture_path", "tsv_path", "clip_path")
#: Integer columns (nullable).
INT_COLUMNS = ("seq", "frame1_start", "frame1_stop", "frame2_start", "frame2_stop",
               "frame3_start", "frame3_stop", "fit_iterations", "fit_n_points")
#: ``dtype`` for ``pandas.read_csv`` of classifier.csv.
CLASSIFIER_DTYPES = {**{c: str for c in TEXT_COLUMNS}, **{c: "Int64" for c in INT_COLUMNS}}
#: Path columns: (column, file under ``OUT/<night>/<run>/``).
PATH_COLUMNS = (("picture_path", "curves/{seq:04d}.png"), ("tsv_path", "curves/{seq:04d}.tsv"),
                ("clip_path", "clips/{seq:04d}.avi"))


def with_output_paths(df: pd.DataFrame, out_dir) -> pd.DataFrame:
    """A copy of ``df`` with ``run_path`` and the path columns of :data:`PATH_COLUMNS`.

    A path is set only when the file exists under ``out_dir`` (the per-run files are
    written before the campaign outputs), so nothing built from them links to a file
    that was not written.  An MP4 clip (``<seq>.mp4``) is used when there is no AVI.
    """
    out = df.copy()
    out_dir = Path(out_dir) if out_dir is not None else None
    if len(out) == 0:
        for col in ("run_path",) + tuple(c for c, _ in PATH_COLUMNS):
            out[col] = pd.Series(dtype=object)
        return out
    out["run_path"] = out["night"].astype(str) + "/" + out["run"].astype(str)
    is_file = _FileLookup(out_dir)
    for col, pattern in PATH_COLUMNS:
        vals = []
        for rp, seq in zip(out["run_path"], out["seq"], strict=True):
            if out_dir is None or pd.isna(seq):
                vals.append("")
                continue
            rel = f"{rp}/{pattern.format(seq=int(seq))}"
            if is_file(rel):
                vals.append(rel)
            elif col == "clip_path" and is_file(rel[:-4] + ".mp4"):
                vals.append(rel[:-4] + ".mp4")
            else:
                vals.append("")
        out[col] = vals
    return out


class _FileLookup:
    """``lookup(rel)``: ``(out_dir / rel).is_file()``, each folder listed once.

    A folder's regular files (symbolic links followed, as ``Path.is_file``) are read
    with one ``os.scandir``; a folder that cannot be listed falls back to asking each
    path, and so does a name ``scandir`` cannot hold (``.``/``..`` parts: the plain
    ``Path.is_file``).
    """

    def __init__(self, out_dir):
        self.out_dir = out_dir
        self.folders = {}

    def __call__(self, rel: str) -> bool:
        folder, _, name = rel.rpartition("/")
        if not name or name in (".", "..") or "\0" in rel \
                or any(p in (".", "..", "") for p in folder.split("/")):
            return (self.out_dir / rel).is_file()
        files = self.folders.get(folder)
        if files is None:
            files = self.folders[folder] = self._list(folder)
        if files is False:
            return (self.out_dir / rel).is_file()
        return name in files

    def _list(self, folder):
        try:
            with os.scandir(self.out_dir / folder) as it:
                return {e.name for e in it if e.is_file()}
        except (FileNotFoundError, NotADirectoryError):
            return set()
        except OSError:
            return False


def _csvt_type(col: str, s: pd.Series) -> str:
    if col in INT_COLUMNS:
        return "Integer"
    if col in TEXT_COLUMNS or col == "valid":
        return "String"
    if pd.api.types.is_bool_dtype(s.dtype):
        return "String"
    if pd.api.types.is_integer_dtype(s.dtype):
        return "Integer"
    if pd.api.types.is_numeric_dtype(s.dtype):
        return "Real"
    return "String"


def write_classifier(path, df: pd.DataFrame) -> None:
    """Write the table as comma-separated UTF-8 with a header, atomically.

    ``valid`` is written ``true``/``false``; empty cells are empty; integer columns
    (:data:`INT_COLUMNS`) as integers; text cells are neutralised against formula
    injection (:mod:`trispec.reports.csvsafe`).  A ``.csvt`` sidecar (GDAL's column
    types, one quoted type per column) is written beside it.
    """
    out = neutralise(df)
    for col, dec in _DECIMALS.items():
        if col in out.columns:
            out[col] = pd.to_numeric(out[col], errors="coerce").round(dec)
    for col in INT_COLUMNS:
        if col in out.columns:
            out[col] = pd.array(pd.to_numeric(out[col], errors="coerce").round(), dtype="Int64")
    out["valid"] = np.where(valid_mask(out), "true", "false")
    with atomic_open(path, "w") as fh:
        out.to_csv(fh, index=False, lineterminator="\n")
    types = ",".join(f'"{_csvt_type(c, out[c])}"' for c in out.columns)
    atomic_write_text(Path(str(path) + "t"), types + "\n")


def read_classifier(path) -> pd.DataFrame:
    """Read a classifier.csv back (``valid`` as bool, text columns as text)."""
    head = pd.read_csv(path, nrows=0).columns
    df = pd.read_csv(path, dtype={k: v for k, v in CLASSIFIER_DTYPES.items() if k in head},
                     keep_default_na=False, na_values={c: [""] for c in head
                                                       if c not in TEXT_COLUMNS})
    df["valid"] = valid_mask(df)
    for col in ("reject_reason", "friction_class", "measured_class"):
        if col in df:
            df[col] = df[col].fillna("")
    return df
