"""Deprecated module: the manifest and run records moved to :mod:`trispec.manifest`.

Kept for one release so scripts keep working; a listed re-export module of the layer
test (``tests/test_layers.py``).
"""

from __future__ import annotations

from ..manifest import (Manifest, file_sha256, input_hashes, load_record, record_of,
                        record_path, remove_run_outputs, remove_stale_temporaries, run_key,
                        write_record)

__all__ = ["Manifest", "file_sha256", "input_hashes", "load_record", "record_of",
           "record_path", "remove_run_outputs", "remove_stale_temporaries", "run_key",
           "write_record"]
