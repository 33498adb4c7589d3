"""Campaign discovery (format contract part A).

A run is any directory that holds ``adcs.log``; its night is its parent directory.
Discovery only lists paths: it opens nothing but directory listings, so it is cheap
and never fails on a broken run (the run fails later, alone).

Run identity
------------
A run is known everywhere (outputs ``OUT/<night>/<run>/``, ``classifier.csv``, the
manifest, the report) by ``<night>/<run>``: the names of its parent and of its own
directory.  Two run directories at different depths or under different sites can
share both names (``siteA/night/run1`` and ``siteB/night/run1``); their outputs would
overwrite each other.  Such a campaign is **refused** (:class:`CampaignLayoutError`,
naming both directories) rather than given path-relative identities: the contract
defines a run's night as its parent directory, so the two are ambiguous by the
contract itself, and keeping ``<night>/<run>`` keeps every output name of part B
unchanged.  The operator renames one of them.  Names are compared exactly: names
differing only in case are distinct runs here, and would collide only in an OUT on
a case-insensitive file system.
"""

from __future__ import annotations

import dataclasses
import fnmatch
import os
from pathlib import Path

from .calibration import CalibrationError
from .readers import LOG_FILES


class CampaignLayoutError(ValueError):
    """The campaign's directories do not give every run a unique ``<night>/<run>``."""


@dataclasses.dataclass(frozen=True)
class RunSpec:
    """One START..STOP run: where its files are.

    Attributes
    ----------
    night, run : str
        Directory names (night is the parent of the run directory).
    path : Path
        The run directory.
    night_path : Path
        The night directory.
    """

    night: str
    run: str
    path: Path
    night_path: Path

    @property
    def run_id(self) -> str:
        """``<night>/<run>``."""
        return f"{self.night}/{self.run}"

    def log_path(self, kind: str) -> Path:
        """Path of a log by kind (key of ``LOG_FILES``)."""
        return self.path / LOG_FILES[kind]

    @property
    def night_calibration(self) -> Path | None:
        """The night's ``calibration.toml`` if present."""
        p = self.night_path / "calibration.toml"
        return p if p.is_file() else None

    @property
    def run_toml(self) -> Path | None:
        """The optional operator settings file."""
        p = self.path / "run.toml"
        return p if p.is_file() else None


@dataclasses.dataclass(frozen=True)
class Campaign:
    """A discovered campaign: root, calibration file and runs in name order."""

    root: Path
    calibration: Path
    runs: tuple[RunSpec, ...]

    @property
    def nights(self) -> list[str]:
        """Night names in order."""
        return sorted({r.night for r in self.runs})


def discover_campaign(root: str | os.PathLike, nights: tuple[str, ...] = ()) -> Campaign:
    """Find the runs of a campaign.

    Parameters
    ----------
    root : path-like
        The campaign directory.
    nights : tuple of str, optional
        Night names or glob patterns to keep (all nights when empty).

    Raises
    ------
    CampaignLayoutError
        If two run directories have the same ``<night>/<run>`` identity (both named).
    CalibrationError
        If ``root/calibration.toml`` is missing.
    FileNotFoundError
        If ``root`` is not a directory.
    """
    root = Path(root)
    if not root.is_dir():
        raise FileNotFoundError(f"{root}: campaign directory not found")
    calib = root / "calibration.toml"
    if not calib.is_file():
        raise CalibrationError(calib, None, "required campaign calibration file not found")
    runs = []
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames.sort()
        if "adcs.log" in filenames:
            p = Path(dirpath)
            if p == root:
                continue
            runs.append(RunSpec(night=p.parent.name, run=p.name, path=p, night_path=p.parent))
            dirnames[:] = [d for d in dirnames if d not in ("1", "2", "3")]
    seen: dict[str, RunSpec] = {}
    for r in runs:
        if r.run_id in seen:
            raise CampaignLayoutError(
                f"two runs of campaign {root} have the same identity {r.run_id!r} "
                f"(night = parent directory, run = directory): {seen[r.run_id].path} and "
                f"{r.path}; their outputs would overwrite each other: rename one")
        seen[r.run_id] = r
    if nights:
        runs = [r for r in runs if any(fnmatch.fnmatchcase(r.night, pat) for pat in nights)]
    runs.sort(key=lambda r: (r.night, r.run))
    return Campaign(root=root, calibration=calib, runs=tuple(runs))
