"""Text cells made safe for spreadsheets and CSV readers (OWASP CSV injection).

Night, run and ``run.toml`` texts come from the campaign and may be hostile. Before
any CSV of OUT is written, every text cell

* that starts with ``=``, ``+``, ``-``, ``@``, a TAB or a CR (a formula to Excel or
  LibreOffice) and is not a number, gets a leading ``'`` (OWASP's rule: the cell is
  then shown as text, and the original is the cell without its first character);
* has its carriage returns turned into line feeds, so that the CSV writer quotes the
  cell (it quotes line feeds but not a lone CR, which readers take for a line end)
  and the rows stay rows.

Numbers and numeric text (``-1``, ``-0.5``) are left as they are.
"""

from __future__ import annotations

import pandas as pd

__all__ = ["neutralise", "safe_text"]

_FORMULA_START = ("=", "+", "-", "@", "\t", "\r")


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def safe_text(value):
    """One cell: ``value`` itself unless it is text that needs neutralising."""
    if not isinstance(value, str) or not value:
        return value
    if value.startswith(_FORMULA_START) and not _is_number(value):
        value = "'" + value
    if "\r" in value:
        value = value.replace("\r\n", "\n").replace("\r", "\n")
    return value


def neutralise(df: pd.DataFrame) -> pd.DataFrame:
    """A copy of ``df`` whose text cells are safe (:func:`safe_text`); other columns as
    they are.
    """
    out = df.copy()
    for col in out.columns:
        if out[col].dtype == object or pd.api.types.is_string_dtype(out[col].dtype):
            out[col] = out[col].map(safe_text)
    return out
