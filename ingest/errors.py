"""The common base of every error about an input file: where, and what is wrong."""

from __future__ import annotations

from pathlib import Path

__all__ = ["FileProblem"]


class FileProblem(Exception):
    """A file cannot be used as it is.

    Parameters
    ----------
    path : path-like
        The file.
    line : int or None
        The 1-based line the problem is on, if it is on one.
    message : str
        What is wrong (and, where it helps, what is allowed).

    The text of the error is ``"<path>, line <line>: <message>"`` (without the line
    part when there is none): the form every message to the user takes.
    """

    #: Longest message kept [characters]: a 10 MB header line must not become a 10 MB
    #: error copied into runs.csv, provenance.json and the console.
    MAX_MESSAGE = 500

    def __init__(self, path, line, message):
        self.path = Path(path)
        self.line = line
        message = str(message)
        if len(message) > self.MAX_MESSAGE:
            message = (message[: self.MAX_MESSAGE]
                       + f"... ({len(message) - self.MAX_MESSAGE} more characters)")
        self.message = message
        where = f"{self.path}" + (f", line {line}" if line else "")
        super().__init__(f"{where}: {message}")
