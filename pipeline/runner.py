"""Deprecated module: kept for one release so scripts keep working.

The campaign runner was split along the data flow (``../shared/architecture.md``):

=====================================  =============================================
old name                               new home
=====================================  =============================================
``process_run``, ``read_run_logs``,    :mod:`trispec.pipeline.run`
``export_signals``, ``RunError``
``RunResult``, ``CurveData``,          :mod:`trispec.pipeline.results`
``CampaignResult``, ``provenance``
``run_campaign``                       :func:`trispec.process.process_campaign`
=====================================  =============================================

This shim is the one place where a lower layer names a higher one; the layer test
(``tests/test_layers.py``) allows it as a listed re-export module.
"""

from __future__ import annotations

from ..process import process_campaign as run_campaign
from .results import CampaignResult, CurveData, RunResult, provenance, provenance_json
from .run import (OPTIONAL_LOGS, REQUIRED_LOGS, RunError, export_signals, process_run,
                  read_run_logs)

__all__ = ["OPTIONAL_LOGS", "REQUIRED_LOGS", "CampaignResult", "CurveData", "RunError",
           "RunResult", "export_signals", "process_run", "provenance", "provenance_json",
           "read_run_logs", "run_campaign"]
