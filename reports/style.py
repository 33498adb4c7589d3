"""The one palette of the outputs: class colours for pictures, report, KML and KMZ.

Thesis Table 5.3 classes in matplotlib's tab10 red / orange / green, so that a curve
has the same colour in its picture, in the report and on the map.
"""

from __future__ import annotations

#: Friction class -> colour as ``#rrggbb``.
CLASS_COLOURS = {"low": "#d62728", "medium": "#ff7f0e", "high": "#2ca02c"}


def kml_colour(rgb: str, alpha: int = 0xFF) -> str:
    """A ``#rrggbb`` colour as KML writes it: ``aabbggrr`` (hexadecimal, lower case)."""
    r, g, b = rgb[1:3], rgb[3:5], rgb[5:7]
    return f"{alpha:02x}{b}{g}{r}".lower()


#: Friction class -> KML colour (``aabbggrr``).
KML_CLASS_COLOURS = {k: kml_colour(v) for k, v in CLASS_COLOURS.items()}
