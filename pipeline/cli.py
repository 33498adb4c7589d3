"""Deprecated location of the command line, now :mod:`trispec.cli` (one release)."""

from __future__ import annotations

from ..cli import cli, main  # noqa: F401

__all__ = ["cli", "main"]
