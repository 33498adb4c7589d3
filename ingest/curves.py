"""Reader of the curve TSV files of the output contract (``<seq>.tsv``).

No physics: the file's two columns as arrays, or a :class:`CurveFileError` that names
the file and what is wrong.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import FileProblem

__all__ = ["CurveFileError", "read_curve_tsv"]


class CurveFileError(FileProblem, ValueError):
    """A curve TSV is not what the output contract says (``path``, ``line``)."""


def read_curve_tsv(path) -> tuple[np.ndarray, np.ndarray]:
    """Read a curve TSV of the output contract (header ``slip_pct<TAB>cof``).

    The one reader of the curve files that ``trispec.reports.curves.write_curve_tsv``
    writes (the input of ``trispec-process invert`` and of the rheology stage of an
    incremental run).

    Parameters
    ----------
    path : path-like

    Returns
    -------
    slip_pct, cof : numpy.ndarray
        [%], [-].

    Raises
    ------
    OSError
        If the file cannot be opened.
    CurveFileError
        If the header or a value is not what the contract says.
    """
    path = Path(path)
    try:
        return _read(path)
    except UnicodeDecodeError as exc:
        raise CurveFileError(path, None, f"not a text file ({exc.reason} at byte "
                             f"{exc.start}): a curve TSV is UTF-8 text") from None


def _read(path: Path) -> tuple[np.ndarray, np.ndarray]:
    with open(path, encoding="utf-8") as fh:
        header = fh.readline().rstrip("\r\n").split("\t")
        if header != ["slip_pct", "cof"]:
            raise CurveFileError(
                path, 1, f"the header must be 'slip_pct<TAB>cof', got {'<TAB>'.join(header)!r}."
            )
        try:
            data = np.loadtxt(fh, delimiter="\t", ndmin=2)
        except ValueError as exc:
            raise CurveFileError(path, None, f"not a two-column numeric TSV ({exc}).") from None
    if data.shape[1] != 2:
        raise CurveFileError(path, None, f"expected 2 columns, got {data.shape[1]}.")
    return data[:, 0], data[:, 1]
