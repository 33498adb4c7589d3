"""``campaign.kml``: the same document as ``campaign.kmz`` for tools that take plain KML.

Built by :func:`trispec.reports.kmz.build_kml_document` (night / run / class folders,
the track, the hidden rejected curves, legend, typed fields); its links point at the
files beside it (``<night>/<run>/curves/<seq>.png``, clips, TSVs) and its icon and
legend at the copies packed in ``campaign.kmz`` (``campaign.kmz/files/...``, which
Google Earth resolves).  Earlier versions held only the valid placemarks; the
README promised both files the same content, so they now have it.
"""

from __future__ import annotations

import pandas as pd

from .kmz import write_kml_file

__all__ = ["write_kml"]


def write_kml(path, classifier: pd.DataFrame, tracks=None, **kwargs) -> None:
    """Write ``campaign.kml`` atomically (keywords: see
    :func:`trispec.reports.kmz.write_kml_file`).
    """
    write_kml_file(path, classifier, tracks, **kwargs)
