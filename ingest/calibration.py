"""Device calibration (format contract A.3), with per-night overrides.

The campaign's ``calibration.toml`` is required; a night's own ``calibration.toml``
overrides single keys of it (table by table).  Every key below is required after
merging, must be a finite number and, except for the force gains, positive.  Force
gains may be negative (a transducer mounted the other way round) but not zero.
"""

from __future__ import annotations

import dataclasses
import math
import re
import tomllib
from pathlib import Path

from .errors import FileProblem

#: Required keys: (table, key) -> description.  Units are in the key names.
REQUIRED_KEYS: dict[tuple[str, str], str] = {
    ("force", "fx_newton_per_volt"): "gain of the longitudinal force channel [N/V]",
    ("force", "fy_newton_per_volt"): "gain of the lateral force channel [N/V]",
    ("force", "fz_newton_per_volt"): "gain of the normal force channel [N/V]",
    ("measuring_wheel", "diameter_m"): "measuring wheel diameter [m]",
    ("measuring_wheel", "encoder_pulses_per_rev"): "measuring wheel encoder [1/rev]",
    ("measuring_wheel", "profile_radius_m"): "crown radius across the rail R_wy [m]",
    ("train_wheel", "diameter_m"): "diameter of the tacho wheelset [m]",
    ("train_wheel", "encoder_pulses_per_rev"): "tacho encoder [1/rev]",
    ("cor_sensor", "pulses_per_m"): "contactless speed sensor [1/m]",
    ("rail", "profile_radius_m"): "rail head crown radius [m]",
    ("material", "youngs_modulus_pa"): "Young's modulus of wheel and rail steel [Pa]",
    ("material", "poisson_ratio"): "Poisson's ratio of the steel [-]",
}

class CalibrationError(FileProblem):
    """A calibration file is missing, unreadable or incomplete."""


@dataclasses.dataclass(frozen=True)
class Calibration:
    """Merged device constants of one night (SI units, see :data:`REQUIRED_KEYS`)."""

    fx_newton_per_volt: float
    fy_newton_per_volt: float
    fz_newton_per_volt: float
    wheel_diameter_m: float
    wheel_pulses_per_rev: float
    wheel_profile_radius_m: float
    train_wheel_diameter_m: float
    train_pulses_per_rev: float
    cor_pulses_per_m: float
    rail_profile_radius_m: float
    youngs_modulus_pa: float
    poisson_ratio: float
    sources: tuple = ()

    @property
    def wheel_m_per_pulse(self) -> float:
        """Measuring-wheel rolling distance per encoder pulse [m]."""
        return math.pi * self.wheel_diameter_m / self.wheel_pulses_per_rev

    @property
    def train_m_per_pulse(self) -> float:
        """Train-wheel rolling distance per tacho pulse [m]."""
        return math.pi * self.train_wheel_diameter_m / self.train_pulses_per_rev

    def as_dict(self) -> dict:
        """Plain dictionary (for provenance records)."""
        d = dataclasses.asdict(self)
        d["sources"] = [str(s) for s in self.sources]
        return d


_FIELD_OF = {
    ("force", "fx_newton_per_volt"): "fx_newton_per_volt",
    ("force", "fy_newton_per_volt"): "fy_newton_per_volt",
    ("force", "fz_newton_per_volt"): "fz_newton_per_volt",
    ("measuring_wheel", "diameter_m"): "wheel_diameter_m",
    ("measuring_wheel", "encoder_pulses_per_rev"): "wheel_pulses_per_rev",
    ("measuring_wheel", "profile_radius_m"): "wheel_profile_radius_m",
    ("train_wheel", "diameter_m"): "train_wheel_diameter_m",
    ("train_wheel", "encoder_pulses_per_rev"): "train_pulses_per_rev",
    ("cor_sensor", "pulses_per_m"): "cor_pulses_per_m",
    ("rail", "profile_radius_m"): "rail_profile_radius_m",
    ("material", "youngs_modulus_pa"): "youngs_modulus_pa",
    ("material", "poisson_ratio"): "poisson_ratio",
}


def read_toml(path: Path) -> dict:
    """Parse a TOML file; errors name the file and the line."""
    try:
        text = Path(path).read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise CalibrationError(path, None, "file not found") from None
    except UnicodeDecodeError as exc:
        raise CalibrationError(path, None, f"not UTF-8 text ({exc})") from None
    except OSError as exc:
        raise CalibrationError(path, None, f"cannot be read ({exc.strerror})") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        m = re.search(r"line (\d+)", str(exc))
        raise CalibrationError(path, int(m.group(1)) if m else None,
                               f"invalid TOML: {exc}") from None


def _key_line(path: Path, table: str, key: str) -> int | None:
    """Line where ``key`` is set in ``path`` (for error messages), if found."""
    try:
        lines = Path(path).read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError):
        return None
    current = None
    for i, line in enumerate(lines, 1):
        s = line.strip()
        if s.startswith("["):
            current = s.strip("[] ")
        elif current == table and re.match(rf"{re.escape(key)}\s*=", s):
            return i
    return None


def load_calibration(campaign_file: Path, night_file: Path | None = None) -> Calibration:
    """Read the campaign calibration and apply a night's overrides.

    Parameters
    ----------
    campaign_file : Path
        The campaign's ``calibration.toml`` (required).
    night_file : Path, optional
        A night's ``calibration.toml``; its keys replace those of the campaign file.

    Raises
    ------
    CalibrationError
        Naming the file (and line where known) that is missing, not TOML, lacks a
        required key or holds a value that is not a valid number.
    """
    merged: dict[tuple[str, str], tuple[object, Path]] = {}
    sources = [campaign_file]
    layers = [(campaign_file, read_toml(campaign_file))]
    if night_file is not None:
        layers.append((night_file, read_toml(night_file)))
        sources.append(night_file)
    for path, doc in layers:
        for table, content in doc.items():
            if not isinstance(content, dict):
                continue
            for key, value in content.items():
                merged[(table, key)] = (value, path)
    values = {}
    for tk, desc in REQUIRED_KEYS.items():
        if tk not in merged:
            raise CalibrationError(campaign_file, None,
                                   f"required key [{tk[0]}] {tk[1]} ({desc}) is missing")
        value, path = merged[tk]
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        ok = ok and math.isfinite(value)
        if ok and tk[0] != "force":
            ok = value > 0 if tk[1] != "poisson_ratio" else 0 <= value < 0.5
        if ok and tk[0] == "force":
            ok = value != 0
        if not ok:
            raise CalibrationError(path, _key_line(path, *tk),
                                   f"[{tk[0]}] {tk[1]} = {value!r} is not a valid {desc}")
        values[_FIELD_OF[tk]] = float(value)
    return Calibration(**values, sources=tuple(sources))
