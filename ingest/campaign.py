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

Symbolic links
--------------
The campaign is read as the directories hold it, and nothing outside it is read:

- a symlinked night or run directory whose target lies **inside** the campaign is
  followed; when its target is also reached without a link, the run is taken once,
  under its real path, and a note names the alias;
- a symlinked directory whose target lies **outside** the campaign, a link that loops
  back to one of its own ancestors and a dangling link are not followed, each with a
  note in :attr:`Campaign.notes` (printed as a warning: a run is not silently lost);
- a file (log, video segment, ``run.toml``, ``calibration.toml``) is read only when it
  resolves inside its own directory (run, night or campaign): a link to a file
  elsewhere is refused with a message naming the link and not its target's content
  (:meth:`RunSpec.outside` / :func:`escapes`), so nothing of a file outside the
  campaign reaches runs.csv, provenance.json or the report.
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


def escapes(path: Path, directory: Path) -> bool:
    """True when ``path`` is a symbolic link (or lies below one) whose target is outside
    ``directory`` (both resolved), i.e. reading it would read a file elsewhere.

    A path that does not exist is not said to escape (the reader reports it missing).
    """
    path = Path(path)
    if not (path.is_symlink() or path.exists()):
        return False
    try:
        target = path.resolve()
        home = Path(directory).resolve()
    except (OSError, RuntimeError):  # a symlink loop
        return True
    return target != home and home not in target.parents


def escape_message(path: Path | None, directory: Path, what: str = "file") -> str:
    """The message for a refused link (names the link, never the target's content);
    without ``path`` only the text after ``<path>: ``."""
    text = (f"symbolic link to a {what} outside {directory}; refused, nothing of it is "
            "read (copy the data into the campaign)")
    return f"{path}: {text}" if path is not None else text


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

    def outside(self, path: Path) -> str | None:
        """The refusal message when ``path`` (a file of this run, or the night's
        ``calibration.toml``) is a link leaving its directory, else None."""
        path = Path(path)
        home = self.night_path if path.parent == self.night_path else self.path
        return escape_message(path, home) if escapes(path, home) else None


@dataclasses.dataclass(frozen=True)
class Campaign:
    """A discovered campaign: root, calibration file, runs in name order and the notes
    of discovery (directories not followed, aliases), each naming the path."""

    root: Path
    calibration: Path
    runs: tuple[RunSpec, ...]
    notes: tuple[str, ...] = ()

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
    if escapes(calib, root):
        raise CalibrationError(calib, None, escape_message(None, root))
    runs, notes = _walk(root)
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
    return Campaign(root=root, calibration=calib, runs=tuple(runs), notes=tuple(notes))


def _walk(root: Path) -> tuple[list[RunSpec], list[str]]:
    """Every directory holding ``adcs.log`` below ``root``, following symlinked
    directories that stay inside the campaign (see the module notes)."""
    home = root.resolve()
    found: dict[Path, list[RunSpec]] = {}
    notes: list[str] = []
    for dirpath, dirnames, filenames in os.walk(root, followlinks=True):
        dirnames.sort()
        here = Path(dirpath)
        real_here = here.resolve()
        keep = []
        for d in dirnames:
            if d in ("1", "2", "3") and "adcs.log" in filenames:
                continue  # a run's camera folders hold no runs
            sub = here / d
            if not sub.is_symlink():
                keep.append(d)
                continue
            try:
                target = sub.resolve(strict=True)
            except (OSError, RuntimeError):
                notes.append(f"{sub}: dangling or looping symbolic link; not followed")
                continue
            if target != home and home not in target.parents:
                notes.append(f"{sub}: symbolic link to a directory outside the campaign "
                             f"({target}); not followed: its runs are not processed "
                             "(copy or bind-mount the data into the campaign)")
            elif target == real_here or target in real_here.parents:
                notes.append(f"{sub}: symbolic link to its own ancestor {target}; "
                             "not followed (it would loop)")
            else:
                keep.append(d)
        dirnames[:] = keep
        if "adcs.log" in filenames and here != root:
            spec = RunSpec(night=here.parent.name, run=here.name, path=here,
                           night_path=here.parent)
            found.setdefault(real_here, []).append(spec)
    runs = []
    for real, specs in found.items():
        direct = [s for s in specs if home / s.path.relative_to(root) == real]
        chosen = direct[0] if direct else specs[0]
        runs.append(chosen)
        for s in specs:
            if s is not chosen:
                notes.append(f"{s.path}: symbolic link to the run directory {chosen.path}; "
                             f"the run is processed once, as {chosen.run_id}")
    return runs, notes
