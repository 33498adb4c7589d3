"""Deprecated location of :mod:`trispec.atomic` (kept for one release)."""

from ..atomic import atomic_open, atomic_path, atomic_write_bytes, atomic_write_text  # noqa: F401

__all__ = ["atomic_open", "atomic_path", "atomic_write_bytes", "atomic_write_text"]
