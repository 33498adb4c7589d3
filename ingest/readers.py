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
* An integer field may carry a ``-`` sign, not a ``+`` (Arrow's integer parser refuses
  it: such a line is refused as ``value``); counters carry no sign at all.
* Time stamps are returned in file order; sorting, duplicate stamps and gaps are the
  synchroniser's business (``trispec.pipeline.sync``).
* :attr:`BadLines.examples` are the first 20 refused lines by line number.

Speed: two paths, one result
----------------------------
The file is read in blocks of ``block_bytes`` cut at line ends.  A block is first
parsed by the *fast path* (:func:`_fast_block`): pyarrow's multi-threaded CSV reader
splits it into columns (floats parsed natively, stamps and integers as strings), the
stamps are converted by Arrow's ISO-8601 parser and checked in fixed byte places
(:func:`decode_stamps`), the integers by Arrow's number parser.  The
fast path accepts a block only when *every* line of it would be accepted by the
line-exact path with the same values: any line it cannot vouch for (a refused line,
a comment, an empty line, a lone CR, a field it would not parse exactly as the
line-exact path) makes it give the block up.  Such a block is cut into sub-blocks of
``_SUB_BLOCK_BYTES``; each is tried fast again, and the ones that hold a bad line go
through the *line-exact path* (:func:`_parse_block`: each line an Arrow string, split
and checked by Arrow kernels), which refuses and counts the bad lines.  So the bad
lines, their counts, reasons and line numbers, and every accepted value are those of
the line-exact path whatever the block sizes (``tests/test_fast_readers.py`` compares
both paths on simulated and fuzzed logs).  A power-cut last line always takes the
line-exact path, on its own.  There is no Python loop over lines.

Where a new per-line check goes: into the line-exact path, which refuses and counts
(:func:`_parse_values` for a rule on one field, e.g. a value kind whose negative values
are ``range``; :func:`_parse_block` for a rule across fields, like the GPS rule), *and*
as a "give the block up" condition into :func:`_fast_block` (the fast path must never
accept a line the line-exact path refuses); ``tests/test_fast_readers.py`` then checks
that the two agree.  Checks across lines (stamps running backwards) belong to
``trispec.pipeline.sync``, which sees the stamps in file order.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.csv as pacsv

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
_INT_RE = r"^-?\d+$"  # no "+": Arrow's integer parser refuses it
_UINT_RE = r"^\d+$"
_BLOCK_BYTES = 32 * 1024 * 1024
#: Size of the sub-blocks a block that holds a bad line is cut into (see the module docstring).
_SUB_BLOCK_BYTES = 256 * 1024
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
        """Count refused lines of one reason; keep the first ones (by line) as examples.

        The examples are the first 20 refused lines of the file by line number, whatever
        the order and the blocks in which the lines were refused.
        """
        n = int(len(line_numbers))
        if n == 0:
            return
        self.count += n
        self.by_reason[reason] = self.by_reason.get(reason, 0) + n
        new = [(int(ln), reason, str(tx)[:80]) for ln, tx in
               zip(line_numbers[:_MAX_EXAMPLES].tolist(), list(texts[:_MAX_EXAMPLES]),
                   strict=False)]
        self.examples = sorted(self.examples + new)[:_MAX_EXAMPLES]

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


def _string_parts(arr: pa.Array) -> tuple[np.ndarray, np.ndarray]:
    """(offsets int64, data uint8) of an Arrow string array, zero copy where possible."""
    bufs = arr.buffers()
    wide = pa.types.is_large_string(arr.type)
    itemsize = 8 if wide else 4
    off = np.frombuffer(bufs[1], dtype=np.int64 if wide else np.int32, count=len(arr) + 1,
                        offset=arr.offset * itemsize).astype(np.int64)
    data = (np.frombuffer(bufs[2], dtype=np.uint8) if bufs[2] is not None
            else np.zeros(0, np.uint8))
    return off, data


#: Lengths a stamp may have: ``YYYY-MM-DDTHH:MM:SSZ`` and with 1 to 9 fraction digits.
_STAMP_LENGTHS = (20, 30)
_NS_MIN = (np.datetime64(f"{UTC_YEARS[0]}-01-01", "ns").astype(np.int64))
_NS_END = (np.datetime64(f"{UTC_YEARS[1] + 1}-01-01", "ns").astype(np.int64))


def decode_stamps(utc: pa.Array) -> tuple[np.ndarray, np.ndarray] | None:
    """Check and convert the stamps of a clean block, vectorised; None if any is bad.

    The stamp decoder of the fast path.  Arrow's ISO-8601 timestamp parser converts
    (it checks every digit and separator, refuses impossible dates such as
    ``2008-02-30``, hour 24, minute or second 60, and more than nine fraction digits);
    what it accepts besides the contract's ``YYYY-MM-DDTHH:MM:SS[.f]Z`` (a space for
    the ``T``, zone offsets, minutes without seconds, a dot without digits) is refused
    by the bytes in fixed places: length 20 or 22-30, ``T`` at 10, ``Z`` at 19 (length
    20) or ``.`` at 19, ``Z`` last; the years outside :data:`UTC_YEARS` by the value.
    This is the rule set of the line-exact path (:data:`_UTC_RE`, :func:`_calendar_ok`,
    ``strptime``); ``tests/test_fast_readers.py`` compares the two on fuzzed stamps.

    Parameters
    ----------
    utc : pyarrow.StringArray or LargeStringArray
        The stamp fields.

    Returns
    -------
    ndarray of int64 or None
        UTC [ns since 1970-01-01T00:00:00Z], or None when a stamp is refused.
    """
    n = len(utc)
    if n == 0:
        return np.zeros(0, np.int64)
    if utc.null_count:
        return None
    try:
        ns = pc.cast(utc, pa.timestamp("ns", "UTC")).cast(pa.int64()).to_numpy(
            zero_copy_only=False)
    except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
        return None
    off, data = _string_parts(utc)
    length = np.diff(off)
    if length.min() < _STAMP_LENGTHS[0] or length.max() > _STAMP_LENGTHS[1]:
        return None
    start = off[:-1]
    b19 = data[start + 19]
    ok = ((data[start + 10] == ord("T")) & (data[off[1:] - 1] == ord("Z"))
          & np.where(length == 20, True, (b19 == ord(".")) & (length >= 22))
          & (ns >= _NS_MIN) & (ns < _NS_END))
    return ns if ok.all() else None


def _fast_block(data: bytes, a: int, b: int, kind: str, n_fields: int, positions: list[int]):
    """The fast path over the whole lines ``data[a:b]``: (utc_ns, values, n_lines), or None.

    None means "give the block up": some line of it is not one the line-exact path
    (:func:`_parse_block`) accepts with exactly these values.  The conditions, each
    the line-exact path's refusal or a difference between the two parsers:

    * the CSV reader fails (a line with the wrong number of fields, bytes that are not
      UTF-8, a field it cannot convert), or yields another number of rows than the
      block has lines (a CR that is not part of a CRLF ends a CSV row);
    * a space anywhere (the CSV reader trims spaces around numbers, the line-exact
      path refuses them);
    * a stamp refused by :func:`decode_stamps` (an empty line or a comment too);
    * a float that is not finite (for finite numbers without spaces Arrow's parser
      accepts a subset of :data:`_FLOAT_RE`, checked by ``tests/test_fast_readers.py``);
      an empty float field outside ``float_or_empty`` columns;
    * an integer field Arrow cannot parse (it refuses a ``+`` sign and, for the
      ``uint32`` counters, any sign), longer than 18 characters, or a counter beyond
      32 bits;
    * a GPS line with empty RD fields and a fix;
    * a negative frame number.

    ``data[a:b]`` holds whole lines only, each ending in LF (CRLF allowed).
    """
    if data.find(b" ", a, b) >= 0:
        return None
    names = [f"f{i}" for i in range(n_fields)]
    spec = LOG_COLUMNS[kind]
    wanted = [names[p] for p in positions]
    types = {wanted[0]: pa.string()}
    for (_, vkind), name in zip(spec, wanted[1:], strict=True):
        types[name] = pa.float64() if vkind == "float" else pa.string()
    try:
        tab = pacsv.read_csv(
            pa.BufferReader(pa.py_buffer(data).slice(a, b - a)),
            read_options=pacsv.ReadOptions(column_names=names),
            parse_options=pacsv.ParseOptions(delimiter="\t", quote_char=False,
                                             ignore_empty_lines=False),
            convert_options=pacsv.ConvertOptions(
                column_types=types, include_columns=wanted, strings_can_be_null=False,
                null_values=[], quoted_strings_can_be_null=False))
    except (pa.ArrowInvalid, pa.ArrowNotImplementedError, pa.ArrowTypeError):
        return None
    n = tab.num_rows
    if data.find(b"\r", a, b) >= 0 and n != int(np.count_nonzero(
            np.frombuffer(data, np.uint8, count=b - a, offset=a) == 10)):
        return None
    stamp_parts = []
    for chunk in tab.column(0).chunks:
        ns = decode_stamps(chunk)
        if ns is None:
            return None
        stamp_parts.append(ns)
    utc_ns = np.concatenate(stamp_parts) if stamp_parts else np.zeros(0, np.int64)
    cols = {}
    for (name, vkind), column in zip(spec, tab.columns[1:], strict=True):
        try:
            if vkind == "float":
                vals = column.to_numpy()
                if not np.isfinite(vals).all():
                    return None
            elif vkind == "float_or_empty":
                empty = pc.equal(pc.utf8_length(column), 0)
                vals = pc.cast(pc.if_else(empty, "nan", column), pa.float64()).to_numpy()
                if not (np.isfinite(vals) | empty.to_numpy()).all():
                    return None
            else:
                if n and pc.max(pc.utf8_length(column)).as_py() > 18:
                    return None
                if vkind == "uint32":
                    raw = pc.cast(column, pa.uint64()).to_numpy()
                    if n and int(raw.max()) > 0xFFFFFFFF:
                        return None
                    vals = raw.astype(np.int64)
                else:
                    vals = pc.cast(column, pa.int64()).to_numpy()
        except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
            return None
        cols[name] = vals
    if kind == "gps" and n:
        empty = np.isnan(cols["rd_x_m"]) | np.isnan(cols["rd_y_m"])
        if (empty & (cols["fix"] > 0)).any():
            return None
    if kind == "frames" and n and int(cols["frame"].min()) < 0:
        return None
    return utc_ns, cols, n


def read_log(path: str | os.PathLike, kind: str, *, block_bytes: int = _BLOCK_BYTES,
             fast: bool = True) -> LogTable:
    """Read one TriSpec ASCII log.

    Parameters
    ----------
    path : path-like
        The log file.
    kind : {'adcs', 'counters', 'tacho', 'gps', 'frames'}
        Which column table of :data:`LOG_COLUMNS` applies.
    block_bytes : int, optional
        Size of the blocks the file is read in (memory bound of the text stage).
    fast : bool, optional
        Try the fast path on each block (default).  ``False`` reads every line by the
        line-exact path: the same result, slower (the reference of the tests).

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
    state = _ReadState(path, kind, 1 + len(spec), fast)
    carry = b""
    with open(path, "rb") as fh:
        while True:
            chunk = fh.read(block_bytes)
            at_end = len(chunk) < block_bytes
            data = carry + chunk if carry else chunk
            if not data:
                break
            cut = data.rfind(b"\n")
            if not at_end and cut < 0:
                carry = data
                continue
            if state.line_offset == 0:
                state.header(data)
            state.lines(data, 0, cut + 1)
            carry = data[cut + 1:]
            del data, chunk
            if at_end:
                if carry:   # the last line has no terminator: cut by a power loss
                    state.exact(carry, last_is_truncated=True)
                break
    pa.default_memory_pool().release_unused()  # give the text buffers back at once
    return state.table()


class _ReadState:
    """Accumulators of :func:`read_log` over the blocks of one file."""

    def __init__(self, path: Path, kind: str, n_fields: int, fast: bool):
        self.path, self.kind, self.fast = path, kind, fast
        self.n_fields, self.positions = n_fields, list(range(n_fields))
        self.has_header = False
        self.bad = BadLines()
        self.utc_parts, self.line_parts = [], []
        self.val_parts: dict[str, list] = {c: [] for c, _ in LOG_COLUMNS[kind]}
        self.line_offset = 0   # lines before the current block

    def header(self, data: bytes) -> None:
        """Take the header (a first line starting with ``#``) from the file's start."""
        nl = data.find(b"\n")
        first = data if nl < 0 else data[:nl]
        if not first.startswith(b"#"):
            return
        text = _lines_array(first)[0][0].as_py()   # as the line-exact path sees it
        self.has_header = True
        self.n_fields, self.positions = _header_positions(self.path, text, self.kind)

    def lines(self, data: bytes, a: int, b: int) -> None:
        """The whole lines ``data[a:b]`` (each ending in LF): fast where clean, else exact."""
        if b <= a:
            return
        if self.line_offset == 0 and self.has_header:
            nl = data.find(b"\n", a, b)
            self.exact(data[a:nl + 1])       # the header line: counted, not data
            a = nl + 1
            if b <= a:
                return
        if self.fast and self._try_fast(data, a, b):
            return
        if not self.fast or b - a <= _SUB_BLOCK_BYTES:
            self.exact(data[a:b])
            return
        start = a
        while start < b:   # one iteration per sub-block, not per line
            end = data.rfind(b"\n", start, min(start + _SUB_BLOCK_BYTES, b)) + 1
            if end <= start:
                end = data.find(b"\n", start + _SUB_BLOCK_BYTES, b) + 1 or b
            if not self._try_fast(data, start, end):
                self.exact(data[start:end])
            start = end

    def _try_fast(self, data: bytes, a: int, b: int) -> bool:
        res = _fast_block(data, a, b, self.kind, self.n_fields, self.positions)
        if res is None:
            return False
        utc_ns, cols, n = res
        self.utc_parts.append(utc_ns)
        self.line_parts.append(np.arange(self.line_offset + 1, self.line_offset + n + 1))
        for name, vals in cols.items():
            self.val_parts[name].append(vals)
        self.line_offset += n
        return True

    def exact(self, block: bytes, last_is_truncated: bool = False) -> None:
        """The line-exact path over ``block`` (:func:`_parse_block`)."""
        lines, n = _lines_array(block)
        line_no = np.arange(self.line_offset + 1, self.line_offset + n + 1)
        self.line_offset += n
        _parse_block(self.path, lines, line_no, self.kind, self.n_fields, self.positions,
                     self.has_header, last_is_truncated, self.bad, self.utc_parts,
                     self.line_parts, self.val_parts)

    def table(self) -> LogTable:
        """The accepted rows; each column's parts are freed once joined (memory)."""
        def join(parts, dtype):
            out = np.concatenate(parts) if parts else np.zeros(0, dtype)
            parts.clear()
            return out

        utc_ns = join(self.utc_parts, np.int64)
        values = {c: join(v, np.float64) for c, v in self.val_parts.items()}
        lines = join(self.line_parts, np.int64)
        return LogTable(self.path, self.kind, utc_ns, values, lines, self.line_offset,
                        self.has_header, self.bad)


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
    if kind == "frames":
        # a frame number counts the frames a camera wrote: never negative
        neg = ok & (cols["frame"] < 0)
        if neg.any():
            bad.add(line_no[neg], "range",
                    lines.filter(pa.array(neg)).to_pylist()[:_MAX_EXAMPLES])
            ok &= ~neg
    utc_parts.append(utc_ns[ok])
    line_parts.append(line_no[ok])
    for name, vals in cols.items():
        val_parts[name].append(vals[ok])
