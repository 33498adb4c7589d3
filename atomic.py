"""Atomic output files: write to a temporary file in the target folder, then rename.

A process killed at any moment leaves either the old file or the complete new one,
never a half-written file under the final name.  (The files are not fsync'ed:
rename is atomic for a killed process; after an operating-system crash the manifest
of the batch runner, not the data files, decides what is redone.)  Temporary files are named
``.<name>.<random>.tmp`` in the target folder (same file system, so ``os.replace`` is
atomic) and are removed on error.

The temporary file is created with ``os.open(O_CREAT | O_EXCL, 0o666)``: a new,
ordinary file (mode 0666 less the user's umask, applied by the kernel) under a name
no other process holds, as :func:`tempfile.mkstemp` would give but without its 0600
mode and the ``chmod`` (and two ``umask`` calls) that corrected it.  Whole-content
writes (:func:`atomic_write_bytes`, :func:`atomic_write_text`,
:func:`atomic_write_many`) go straight through ``os.write``: per file one ``open``,
``write``, ``close`` and ``rename``.
"""

from __future__ import annotations

import contextlib
import os
import random
from pathlib import Path
from typing import IO, Iterable, Iterator

_FLAGS = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0) \
    | getattr(os, "O_BINARY", 0)
_CHARS = "abcdefghijklmnopqrstuvwxyz0123456789_"
_rng: tuple[int, random.Random] | None = None


def _random_part() -> str:
    """8 random characters (as :mod:`tempfile`'s names; a fresh generator after fork)."""
    global _rng
    pid = os.getpid()
    if _rng is None or _rng[0] != pid:
        _rng = (pid, random.Random())
    return "".join(_rng[1].choices(_CHARS, k=8))


def _create_temporary(path: str) -> tuple[int, str]:
    """(descriptor, name) of a new ``.<name>.<random>.tmp`` beside ``path``."""
    folder, name = os.path.split(path)
    for _ in range(10_000):
        tmp = os.path.join(folder, f".{name}.{_random_part()}.tmp")
        try:
            return os.open(tmp, _FLAGS, 0o666), tmp
        except FileExistsError:
            continue
    raise FileExistsError(f"no free temporary name beside {path}")


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; rename it onto ``path`` on success.

    Use this for writers that want a file name (OpenCV, matplotlib).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = _create_temporary(os.fspath(path))
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.replace(tmp_path, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp_path.unlink()
        raise


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike, mode: str = "w", **kwargs) -> Iterator[IO]:
    """Open a temporary file for writing; it replaces ``path`` when the block ends."""
    if "w" not in mode:
        raise ValueError(f"atomic_open writes only; got mode {mode!r}")
    if "b" not in mode:
        kwargs.setdefault("encoding", "utf-8")
        kwargs.setdefault("newline", "")
    with atomic_path(path) as tmp, open(tmp, mode, **kwargs) as fh:
        yield fh


def _write_file(path: str, data: bytes) -> None:
    """Write ``data`` to a new temporary beside ``path`` (folder exists), rename it."""
    fd, tmp = _create_temporary(path)
    try:
        try:
            view = memoryview(data)
            while view:
                view = view[os.write(fd, view):]
        finally:
            os.close(fd)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    path = os.fspath(path)
    folder = os.path.dirname(path)
    if folder:
        os.makedirs(folder, exist_ok=True)
    _write_file(path, data)


def atomic_write_many(items: Iterable[tuple[str | os.PathLike, bytes]]) -> None:
    """Write each ``(path, data)`` atomically (:func:`atomic_write_bytes`), each folder
    made once.  A kill between two files leaves the earlier ones complete, the later ones
    absent (or old), none half-written.
    """
    made = set()
    for path, data in items:
        path = os.fspath(path)
        folder = os.path.dirname(path)
        if folder and folder not in made:
            os.makedirs(folder, exist_ok=True)
            made.add(folder)
        _write_file(path, data)
