"""trispec: processing pipeline for the TriSpec train-borne tribometer.

Sub-packages
------------
ingest     campaign discovery, calibration, one reader per raw log kind, AVI index
model      the friction physics of the thesis as pure vectorised functions
pipeline   synchronisation, cycle cutting, checks, fitting, statistics, runner, CLI
reports    classifier CSV, curve TSV/PNG, KML/KMZ, clips, statistics report
simulator  the recorder simulator that writes campaigns in the raw layout
"""

__version__ = "0.2.0"
