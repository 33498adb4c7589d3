"""The one list of reasons a detected cycle can be rejected for.

Every cycle in ``classifier.csv`` is either valid (empty ``reject_reason``) or carries
one or more of these codes, joined by ``;`` in order of precedence (most basic first).
The thesis rejected curves by eye (section 5.4.6.7); these checks replace that.
A cycle without a position (no GPS fix and no odometer bridge) stays valid: its
``position_source`` is ``none`` and it gets no placemark.
"""

from __future__ import annotations

#: Code -> meaning, in order of precedence: the order ``reject_reason`` lists them in.
REASONS: dict[str, str] = {
    "incomplete": "the cycle is cut by the start or end of the run, or a step is missing",
    "data_gap": "a force or speed log has a gap longer than the allowed interpolation span",
    "wheel_lifted": "Fz dropped below the wheel-down threshold during the cycle",
    "too_slow": "train speed below the minimum measuring speed during the cycle",
    "speed_unreliable": "train speed from the tacho disagrees with the cor sensor",
    "force_saturated": "a force channel reached the charge-amplifier output limit",
    "slip_too_small": "the traction half did not reach the minimum slip amplitude",
    "not_monotonic": "slip does not rise then fall as the four-step programme demands "
                     "(a half of the wrong length, a half crossing to the other sign, or a "
                     "cycle starting before the previous one ended)",
    "half_slip_unmeasured": "the COF at half the maximum slip (the classifier value) could "
                            "not be measured: too few samples near slip_max/2 on both "
                            "traction branches (the slip jumps over it)",
    "fit_failed": "the Eq. 5.2 fit did not converge or fits the curve poorly",
}


def check_reason(code: str) -> str:
    """Return ``code`` if it is a known reason, raise ``ValueError`` otherwise."""
    if code not in REASONS:
        raise ValueError(
            f"Invalid reject reason {code!r}. Allowed values are {sorted(REASONS)}."
        )
    return code
