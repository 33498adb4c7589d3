"""Deprecated location of the ``model`` command group, now :mod:`trispec.cli.model`."""

from __future__ import annotations

from ..cli.model import CONTACT_KEYS, CURVE_COLUMNS, model  # noqa: F401

__all__ = ["CONTACT_KEYS", "CURVE_COLUMNS", "model"]
