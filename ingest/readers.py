"""Readers for the ASCII logs of a TriSpec run (format contract part A.1).

One reader, :func:`read_log`, serves every log kind; the kinds differ only in their
column table :data:`LOG_COLUMNS`.  The readers know the file format and nothing of
physics: they return time stamps and raw numbers (volts, pulse counts, RD metres,
frame numbers) exactly as written, plus an account of every line they refused.

What the reader does with imperfect lines (part C of the contract)
-----------------------------------------------------------------
* CRLF and LF line ends are both accepted; bytes outside ASCII are replaced before
  parsing so garbage can never break the decoder.
* A first line starting with ``#`` is the header and names the columns (any order;
  unknown extra columns are ignored; a missing required column is a
  :class:`LogFormatError` naming file and line 1).  Without a header (old firmware)
  the columns are taken in the order of :data:`LOG_COLUMNS`.  Later lines starting
  with ``#`` are comments; empty lines are ignored.
* A line with the wrong number of fields, a malformed time stamp or a field that is
  not a number is *refused*: it is dropped and counted in :class:`BadLines`, with its
  line number and reason.  Nothing is invented, nothing is guessed.
* A time stamp must name a real instant: year 1990 to 2099 (:data:`UTC_YEARS`; the
  recorder's GPS-disciplined clock cannot be earlier, and a year outside would also
  overflow the nanosecond stamps), month 1-12, a day that exists in that month (leap
  years by the Gregorian rule), hour < 24, minute < 60, second < 60.  A leap second
  (``23:59:60``) is refused like any other impossible stamp: the GPS-disciplined
  clock of the recorder does not write one, and one lost line in years is harmless.
  Such lines are refused as ``utc`` (Arrow's ``strptime`` alone would roll
  ``2008-02-30`` into March).
* A last line without line terminator was cut by a power loss: it is refused as
  ``truncated`` even if it happens to parse.
* Time stamps are returned in file order; sorting, duplicate stamps and gaps are the
  synchroniser's business (``trispec.pipeline.sync``).

Speed: the file is read in large blocks; each block becomes one Arrow string array
(zero copy over the bytes), split and converted by Arrow compute kernels.  There is no
Python loop over lines.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from .errors import FileProblem

#: Columns after ``utc`` of each log kind, in the order of old (headerless) firmware,
#: with their value kind: ``float``, ``uint32`` (wrapping counters), ``int`` or
#: ``float_or_empty`` (RD fields, empty while there is no GPS fix).
LOG_COLUMNS: dict[str, tuple[tuple[str, str], ...]] = {
    "adcs": (("fx_V", "float"), ("fy_V", "float"), ("fz_V", "float")),
    "counters": (("wheel_pulses", "uint32"), ("cor_pulses", "uint32")),
    "tacho": (("train_pulses", "uint32"), ("distance_m", "float")),
    "gps": (("rd_x_m", "float_or_empty"), ("rd_y_m", "float_or_empty"),
            ("fix", "int"), ("switch", "int")),
    "frames": (("frame", "int"),),
}

#: File name of each log kind inside a run directory.
LOG_FILES: dict[str, str] = {
    "adcs": "adcs.log",
    "counters": "counters.log",
    "tacho": "tacho.log",
    "gps": "wissel.gpslog",
    "frames1": "1.log",
    "frames2": "2.log",
    "frames3": "3.log",
}

_UTC_RE = r"^\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d(\.\d{1,9})?Z$"
_FLOAT_RE = r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$"
_INT_RE = r"^[+-]?\d+$"
_UINT_RE = r"^\d+$"
_BLOCK_BYTES = 32 * 1024 * 1024
_MAX_EXAMPLES = 20


class LogError(FileProblem):
    """A log could not be used at all.  ``path`` and ``line`` locate the problem."""


class LogFormatError(LogError):
    """The header or overall structure of a log is wrong."""


class MissingLogError(LogError):
    """A required log file is absent."""


@dataclasses.dataclass
class BadLines:
    """Account of the lines a reader refused.

    Attributes
    ----------
    count : int
        Number of refused lines.
    by_reason : dict
        Count per reason (``fields``, ``utc``, ``value``, ``range``, ``truncated``).
    examples : list of tuple
        Up to 20 ``(line_number, reason, text)`` of refused lines, first ones first.
    """

    count: int = 0
    by_reason: dict = dataclasses.field(default_factory=dict)
    examples: list = dataclasses.field(default_factory=list)

    def add(self, line_numbers: np.ndarray, reason: str, texts) -> None:
        """Count refused lines of one reason; keep the first ones as examples."""
        n = int(len(line_numbers))
        if n == 0:
            return
        self.count += n
        self.by_reason[reason] = self.by_reason.get(reason, 0) + n
        room = _MAX_EXAMPLES - len(self.examples)
        for ln, tx in zip(line_numbers[:room].tolist(), list(texts[:room]), strict=False):
            self.examples.append((int(ln), reason, str(tx)[:80]))

    def summary(self) -> str:
        """One line: count, reasons and the first refused line."""
        if not self.count:
            return "no bad lines"
        reasons = ", ".join(f"{k}: {v}" for k, v in sorted(self.by_reason.items()))
        ln, why, text = min(self.examples)
        return f"{self.count} bad lines ({reasons}); first at line {ln} ({why}): {text!r}"


@dataclasses.dataclass
class LogTable:
    """The accepted lines of one log, in file order.

    Attributes
    ----------
    path : Path
        The file read.
    kind : str
        Key of :data:`LOG_COLUMNS`.
    utc_ns : numpy.ndarray of int64
        UTC time stamps [ns since 1970-01-01T00:00:00Z].
    values : dict of str to numpy.ndarray
        Raw column values (float64, or int64 for counters and integers; NaN for empty
        RD fields).
    line : numpy.ndarray of int64
        1-based line number in the file of every accepted row (for messages).
    n_lines : int
        Number of lines in the file, header included.
    has_header : bool
        Whether the file had a header line.
    bad : BadLines
        What was refused and why.
    """

    path: Path
    kind: str
    utc_ns: np.ndarray
    values: dict
    line: np.ndarray
    n_lines: int
    has_header: bool
    bad: BadLines

    def __len__(self) -> int:
        return len(self.utc_ns)

    @property
    def bad_fraction(self) -> float:
        """Refused data lines over all data lines."""
        n_data = self.n_lines - int(self.has_header)
        return self.bad.count / n_data if n_data else 0.0


def _lines_array(block: bytes) -> tuple[pa.Array, int]:
    """Arrow string array of the lines of ``block`` (no terminators, ASCII only)."""
    buf = np.frombuffer(block, dtype=np.uint8)
    if (buf >= 128).any() or (buf == 0).any():
        buf = buf.copy()
        buf[(buf >= 128) | (buf == 0)] = ord("?")
    nl = np.flatnonzero(buf == 10)
    ends = nl + 1
    if len(ends) == 0 or ends[-1] != len(buf):
        ends = np.concatenate([ends, [len(buf)]])
    offsets = np.concatenate([[0], ends]).astype(np.int64)
    arr = pa.LargeStringArray.from_buffers(
        len(ends), pa.py_buffer(offsets), pa.py_buffer(buf))
    return pc.ascii_rtrim(arr, characters="\r\n"), len(ends)


#: Years a stamp may carry: the recorder's GPS-disciplined clock cannot be earlier, and
#: 2100 is the end of the plausible (and of the simple Gregorian leap) range.
UTC_YEARS = (1990, 2099)

_DAYS_IN_MONTH = np.array([0, 31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31], np.int64)


def _calendar_ok(utc: pa.Array, ok: pa.Array) -> pa.Array:
    """Whether each stamp names a real instant (see the module docstring).

    Arrow's ``strptime`` rolls ``2008-02-30`` over into March; this check refuses it:
    year in :data:`UTC_YEARS`, month 1-12, day valid for the month (leap years
    included), hour < 24, minute < 60, second < 60 (a leap second ``:60`` is refused).
    """
    fields = {}
    for name, a, b in (("y", 0, 4), ("mo", 5, 7), ("d", 8, 10), ("h", 11, 13),
                       ("mi", 14, 16), ("s", 17, 19)):
        part = pc.if_else(ok, pc.utf8_slice_codeunits(utc, a, b), "0")
        fields[name] = pc.cast(pc.fill_null(part, "0"), pa.int64()).to_numpy(
            zero_copy_only=False)
    y, mo, d = fields["y"], fields["mo"], fields["d"]
    leap = (y % 4 == 0) & ((y % 100 != 0) | (y % 400 == 0))
    month_ok = (mo >= 1) & (mo <= 12)
    days = _DAYS_IN_MONTH[np.where(month_ok, mo, 0)] + (leap & (mo == 2))
    good = ((y >= UTC_YEARS[0]) & (y <= UTC_YEARS[1]) & month_ok & (d >= 1) & (d <= days)
            & (fields["h"] < 24) & (fields["mi"] < 60) & (fields["s"] < 60))
    return pc.and_(ok, pa.array(good))


def _parse_utc_ns(utc: pa.Array) -> tuple[np.ndarray, np.ndarray]:
    """Parse ``YYYY-MM-DDTHH:MM:SS.fZ`` stamps; return (ns int64, ok bool)."""
    ok = pc.fill_null(pc.match_substring_regex(utc, _UTC_RE), False)
    ok = _calendar_ok(utc, ok)
    sec = pc.strptime(pc.utf8_slice_codeunits(utc, 0, 19), format="%Y-%m-%dT%H:%M:%S",
                      unit="s", error_is_null=True)
    ok = pc.and_(ok, pc.is_valid(sec))
    frac = pc.struct_field(pc.extract_regex(utc, r"\.(?P<f>\d{1,9})Z$"), [0])
    frac = pc.fill_null(frac, "")
    frac = pc.utf8_rpad(frac, width=9, padding="0")
    frac = pc.utf8_slice_codeunits(frac, 0, 9)
    ok_np = ok.to_numpy(zero_copy_only=False)
    sec_np = pc.fill_null(sec.cast(pa.int64()), 0).to_numpy(zero_copy_only=False)
    frac_np = pc.cast(pc.if_else(ok, frac, "000000000"), pa.int64()).to_numpy(
        zero_copy_only=False)
    return sec_np * 1_000_000_000 + frac_np, ok_np


def _parse_values(col: pa.Array, kind: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Convert one field column; return (values, ok, out_of_range)."""
    n = len(col)
    if kind in ("float", "float_or_empty"):
        ok = pc.fill_null(pc.match_substring_regex(col, _FLOAT_RE), False)
        empty = pc.equal(pc.utf8_length(col), 0) if kind == "float_or_empty" else None
        vals = pc.cast(pc.if_else(ok, col, "nan"), pa.float64()).to_numpy(zero_copy_only=False)
        ok_np = ok.to_numpy(zero_copy_only=False)
        if empty is not None:
            ok_np = ok_np | empty.to_numpy(zero_copy_only=False)
        rng = ok_np & ~np.isfinite(vals)
        if empty is not None:
            rng &= ~empty.to_numpy(zero_copy_only=False)
        return vals, ok_np & ~rng, rng
    pattern = _UINT_RE if kind == "uint32" else _INT_RE
    ok = pc.fill_null(pc.match_substring_regex(col, pattern), False)
    ok = pc.and_(ok, pc.less_equal(pc.utf8_length(col), 18))
    vals = pc.cast(pc.if_else(ok, col, "0"), pa.int64()).to_numpy(zero_copy_only=False)
    ok_np = ok.to_numpy(zero_copy_only=False)
    rng = np.zeros(n, bool)
    if kind == "uint32":
        rng = ok_np & (vals > 0xFFFFFFFF)
    return vals, ok_np & ~rng, rng


def _header_positions(path, header_line: str, kind: str) -> tuple[int, list[int]]:
    """Map the columns of :data:`LOG_COLUMNS` to field positions named by the header."""
    names = header_line.lstrip("#").replace("\t", " ").split()
    expected = ["utc"] + [c for c, _ in LOG_COLUMNS[kind]]
    missing = [c for c in expected if c not in names]
    if missing:
        raise LogFormatError(
            path, 1, f"header names columns {names}, but {missing} is missing; "
            f"a {Path(path).name} needs {expected}")
    return len(names), [names.index(c) for c in expected]


def read_log(path: str | os.PathLike, kind: str, *, block_bytes: int = _BLOCK_BYTES) -> LogTable:
    """Read one TriSpec ASCII log.

    Parameters
    ----------
    path : path-like
        The log file.
    kind : {'adcs', 'counters', 'tacho', 'gps', 'frames'}
        Which column table of :data:`LOG_COLUMNS` applies.
    block_bytes : int, optional
        Size of the blocks the file is read in (memory bound of the text stage).

    Returns
    -------
    LogTable
        The accepted rows and the account of refused lines.

    Raises
    ------
    MissingLogError
        If the file does not exist.
    LogFormatError
        If the header lacks a required column.
    """
    path = Path(path)
    if kind not in LOG_COLUMNS:
        raise ValueError(f"Invalid log kind {kind!r}. Allowed values are {sorted(LOG_COLUMNS)}.")
    if not path.is_file():
        raise MissingLogError(path, None, "file not found")
    spec = LOG_COLUMNS[kind]
    n_fields = 1 + len(spec)
    positions = list(range(n_fields))
    has_header = False
    bad = BadLines()
    utc_parts, line_parts = [], []
    val_parts: dict[str, list] = {c: [] for c, _ in spec}
    line_offset = 0  # number of lines before the current block
    carry = b""
    size = path.stat().st_size
    ends_with_newline = True
    with open(path, "rb") as fh:
        if size:
            fh.seek(size - 1)
            ends_with_newline = fh.read(1) == b"\n"
            fh.seek(0)
        first_block = True
        while True:
            chunk = fh.read(block_bytes)
            at_end = len(chunk) < block_bytes
            data = carry + chunk
            if not data:
                break
            if at_end:
                block, carry = data, b""
            else:
                cut = data.rfind(b"\n")
                if cut < 0:
                    carry = data
                    continue
                block, carry = data[:cut + 1], data[cut + 1:]
            lines, n = _lines_array(block)
            line_no = np.arange(line_offset + 1, line_offset + n + 1)
            if first_block and n:
                first = lines[0].as_py()
                if first.startswith("#"):
                    has_header = True
                    n_fields, positions = _header_positions(path, first, kind)
                first_block = False
            line_offset += n
            _parse_block(path, lines, line_no, kind, n_fields, positions, has_header,
                         at_end and not ends_with_newline and not carry,
                         bad, utc_parts, line_parts, val_parts)
            if at_end and not carry:
                break
    n_lines = line_offset
    pa.default_memory_pool().release_unused()  # give the text buffers back at once
    utc_ns = np.concatenate(utc_parts) if utc_parts else np.zeros(0, np.int64)
    values = {c: (np.concatenate(v) if v else np.zeros(0)) for c, v in val_parts.items()}
    lines_acc = np.concatenate(line_parts) if line_parts else np.zeros(0, np.int64)
    return LogTable(path, kind, utc_ns, values, lines_acc, n_lines, has_header, bad)


def _parse_block(path, lines, line_no, kind, n_fields, positions, has_header,
                 last_is_truncated, bad, utc_parts, line_parts, val_parts):
    """Parse the lines of one block into the accumulators (see :func:`read_log`)."""
    spec = LOG_COLUMNS[kind]
    keep = np.ones(len(lines), bool)
    if has_header and line_no[0] == 1:
        keep[0] = False
    lengths = pc.utf8_length(lines).to_numpy(zero_copy_only=False)
    comment = pc.starts_with(lines, "#").to_numpy(zero_copy_only=False)
    keep &= (lengths > 0) & ~comment
    if last_is_truncated and len(lines):
        if keep[-1]:
            bad.add(line_no[-1:], "truncated", [lines[-1].as_py()])
        keep[-1] = False
    idx = np.flatnonzero(keep)
    lines = lines.take(pa.array(idx))
    line_no = line_no[idx]
    parts = pc.split_pattern(lines, "\t")
    counts = pc.list_value_length(parts).to_numpy(zero_copy_only=False)
    good = counts == n_fields
    if (~good).any():
        bad.add(line_no[~good], "fields", lines.filter(pa.array(~good)).to_pylist()[:_MAX_EXAMPLES])
    parts = parts.filter(pa.array(good))
    lines = lines.filter(pa.array(good))
    line_no = line_no[good]
    if len(line_no) == 0:
        return
    utc_ns, ok = _parse_utc_ns(pc.list_element(parts, positions[0]))
    if (~ok).any():
        bad.add(line_no[~ok], "utc", lines.filter(pa.array(~ok)).to_pylist()[:_MAX_EXAMPLES])
    cols = {}
    for (name, vkind), pos in zip(spec, positions[1:], strict=True):
        vals, vok, rng = _parse_values(pc.list_element(parts, pos), vkind)
        for reason, sel in (("range", ok & rng), ("value", ok & ~vok & ~rng)):
            if sel.any():
                bad.add(line_no[sel], reason,
                        lines.filter(pa.array(sel)).to_pylist()[:_MAX_EXAMPLES])
        ok = ok & vok
        cols[name] = vals
    if kind == "gps":
        # RD fields may be empty only while there is no fix
        empty = np.isnan(cols["rd_x_m"]) | np.isnan(cols["rd_y_m"])
        wrong = ok & empty & (cols["fix"] > 0)
        if wrong.any():
            bad.add(line_no[wrong], "value",
                    lines.filter(pa.array(wrong)).to_pylist()[:_MAX_EXAMPLES])
            ok &= ~wrong
    utc_parts.append(utc_ns[ok])
    line_parts.append(line_no[ok])
    for name, vals in cols.items():
        val_parts[name].append(vals[ok])
