"""Deprecated location of the ``invert`` command, now :mod:`trispec.cli.invert`."""

from __future__ import annotations

from ..cli.invert import invert, read_curve_tsv  # noqa: F401

__all__ = ["invert", "read_curve_tsv"]
