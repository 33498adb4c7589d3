"""Spectral scenes of the VIS and NIR cameras (cameras 2 and 3): layers on the rail head.

What a simulated spectral frame is
----------------------------------
The TriSpec spectral cameras are imaging spectrographs (thesis 5.4.3): the sensor
sees one line across the rail head; one frame axis is the position along that line
and the other the wavelength.  The simulator lays its frames out as follows (the
pipeline is not told any of it: it finds the rail head and the dark rows from the
data, ``trispec.pipeline.spectral``):

* columns (x): position across the track; the rail head is a bright band about a
  fifth of the frame wide, its centre drifting slowly across the frame (+-15 % of the
  width: the measuring wagon sways, the bogie moves in curves); outside it the
  ballast (grey stones, reflectance ~0.12, texture moving with the odometer);
* rows 0-15: the 20-bit frame code of :mod:`trispec.simulator.video` (white 65535);
* rows 16-23: sensor rows under the slit mask, dark (offset + read noise only);
* rows 24..: wavelength, linear from :data:`WAVELENGTH_NM` ``[cam][0]`` (row 24) to
  ``[cam][1]`` (last row): VIS 400-1000 nm, NIR 900-1700 nm.

Signal in digital numbers: ``DN = dark + K g(t) L_T(lambda) R(x, lambda) + noise``,
with a halogen lamp (black body, colour temperature drifting 2800-3300 K per run),
the exposure ``g(t)`` varying slowly (+-35 %) with occasional auto-exposure steps,
shot and read noise, and dead pixels (stuck at 0) and hot pixels (stuck at 65535),
0.05 % each, fixed per run and camera; values clip to 0..65535 and are those of a
12-bit converter (multiples of 16).

The rail-head reflectance ``R`` is an areal (linear) mix of five layers
(:data:`ENDMEMBERS`): clean steel; the leaf layer (chlorophyll absorption at 680 nm,
green peak at 550 nm, red edge at 715 nm, leaf water at 1450 nm); a water film
(absorption at 970, 1200 and 1450 nm); rust (Fe3+ charge transfer below 550 nm, dip at
900 nm); grease (dark, C-H at 1210 nm and 1400 nm).  The mix of a cycle follows the
layer that sets its friction: :data:`CLASS_MIX` per curve class of
``simulator.config.CURVE_CLASSES`` (classes of other names by the Table-5.3 class of
the cycle's true ``cof_half_slip``), drawn per cycle from a Dirichlet around that mean;
frames between cycles and while the wheel is up see the layer of the nearest cycle.
With ``spectral_scene="layers_no_information"`` each cycle's mix is that of a class
drawn at random, independent of its friction: the spectra then carry no information.

These spectra are plausible shapes, not measured ones: a classifier trained on them
measures the machinery (reading, rail-head finding, normalisation, grouped
evaluation), not whether real layers can be told apart.

Determinism: every draw comes from :func:`trispec.simulator.run.aux_rng` generators
of purposes 200+ (run level) and a generator keyed by the frame number (per frame),
so the other logs and cameras are byte-identical with and without spectral scenes.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "CLASS_MIX",
    "DARK_ROWS",
    "ENDMEMBERS",
    "SCENES",
    "SCENE_ROW0",
    "WAVELENGTH_NM",
    "SpectralRunScene",
    "endmember_reflectance",
    "wavelengths",
]

SCENES: tuple[str, ...] = ("pattern", "layers", "layers_no_information")
"""Allowed ``SimConfig.spectral_scene``: ``pattern`` (the plain moving sine pattern,
the default: no layers), ``layers`` (spectra of the friction-setting layer),
``layers_no_information`` (the same layers, mixed independently of friction)."""
ENDMEMBERS: tuple[str, ...] = ("steel", "leaf", "water", "rust", "grease")
WAVELENGTH_NM = {2: (400.0, 1000.0), 3: (900.0, 1700.0)}
DARK_ROWS = slice(16, 24)
SCENE_ROW0 = 24
# mean areal fractions (steel, leaf, water, rust, grease) of the layer behind a class
CLASS_MIX: dict[str, tuple[float, ...]] = {
    "High 1": (0.82, 0.00, 0.02, 0.15, 0.01),
    "High 2": (0.86, 0.00, 0.06, 0.07, 0.01),
    "High 3": (0.70, 0.03, 0.17, 0.08, 0.02),
    "Medium": (0.50, 0.05, 0.30, 0.05, 0.10),
    "Low": (0.30, 0.50, 0.15, 0.02, 0.03),
}
_BY_TABLE53 = {"high": "High 2", "medium": "Medium", "low": "Low"}
_DIRICHLET = 40.0  # concentration of the per-cycle mix around its class mean


def wavelengths(cam: int, height: int) -> np.ndarray:
    """Wavelength [nm] of every scene row (rows ``SCENE_ROW0..height-1``)."""
    lo, hi = WAVELENGTH_NM[cam]
    return np.linspace(lo, hi, height - SCENE_ROW0)


def _gauss(lam, mu, sd):
    return np.exp(-0.5 * ((lam - mu) / sd) ** 2)


def endmember_reflectance(lam_nm) -> np.ndarray:
    """Reflectance (0..1) of the :data:`ENDMEMBERS` at ``lam_nm``: shape (5, n)."""
    lam = np.asarray(lam_nm, float)
    steel = 0.50 + 0.08 * (lam - 400.0) / 1300.0
    edge = 1.0 / (1.0 + np.exp(-(lam - 715.0) / 18.0))
    leaf = (0.05 + 0.05 * _gauss(lam, 550, 35) - 0.035 * _gauss(lam, 680, 25)
            + 0.38 * edge - 0.25 * _gauss(lam, 1450, 60) * edge - 0.10 * _gauss(lam, 1200, 50))
    water_abs = (0.15 * _gauss(lam, 970, 30) + 0.35 * _gauss(lam, 1200, 40)
                 + 1.6 * _gauss(lam, 1450, 55) + 0.1 * (lam > 1300))
    water = steel * np.exp(-water_abs)
    rust = (0.05 + 0.30 / (1.0 + np.exp(-(lam - 600.0) / 40.0)) - 0.08 * _gauss(lam, 900, 60))
    grease = 0.12 + 0.04 * (lam - 400.0) / 1300.0 - 0.05 * _gauss(lam, 1210, 30) \
        - 0.04 * _gauss(lam, 1400, 40)
    return np.clip(np.stack([steel, leaf, water, rust, grease]), 0.005, 1.0)


def _planck(lam_nm, temp_k):
    lam = np.asarray(lam_nm, float) * 1e-9
    x = 1.4388e-2 / (lam * temp_k)
    b = 1.0 / (lam ** 5 * np.expm1(x))
    return b / b.max()


class SpectralRunScene:
    """The spectral state of one camera over one run (built by :meth:`build`)."""

    def __init__(self, cam, width, height, key, fractions, gain, temp_k, centre_px,
                 half_width_px, stuck, noise_scale=1.0):
        self.noise_scale = float(noise_scale)
        self.cam, self.width, self.height, self.key = cam, width, height, key
        self.fractions = fractions  # (n_frames, 5)
        self.gain = gain  # (n_frames,)
        self.temp_k = temp_k
        self.centre_px = centre_px  # (n_frames,)
        self.half_width_px = half_width_px
        self.stuck = stuck  # (flat index array, values)
        lam = wavelengths(cam, height)
        self.lam = lam
        self.endmembers = endmember_reflectance(lam)  # (5, n_rows)
        self.lamp = _planck(lam, temp_k)

    @classmethod
    def build(cls, cam: int, size: tuple[int, int], frame_t_s: np.ndarray,
              cycle_starts_s: np.ndarray, cycle_mix_names: list, rng: np.random.Generator,
              key: tuple, noise_scale: float = 1.0) -> "SpectralRunScene":
        """Draw the run-level state of one camera.

        Parameters
        ----------
        cam : int
            2 (VIS) or 3 (NIR).
        size : (int, int)
            Frame (width, height) [px].
        frame_t_s : numpy.ndarray
            Time of every written frame after START [s].
        cycle_starts_s : numpy.ndarray
            Start of every cycle [s] (sorted).
        cycle_mix_names : list of str
            Key of :data:`CLASS_MIX` per cycle (the layer behind it).
        rng : numpy.random.Generator
            Run-level generator (an ``aux_rng``).
        key : tuple of int
            Seeds the per-frame generators (noise), with the frame number appended.
        noise_scale : float
            Factor on the read and shot noise (``SimConfig.spectral_noise``; 1 is a
            camera of ~12 bits with a full well of ~20 ke-; lower values make smaller,
            faster segments for tests).
        """
        w, h = size
        n_cyc = len(cycle_starts_s)
        means = np.array([CLASS_MIX[nm] for nm in cycle_mix_names]) if n_cyc else \
            np.array([CLASS_MIX["High 2"]])
        cyc_frac = np.array([rng.dirichlet(_DIRICHLET * np.maximum(m, 1e-3)) for m in means])
        t = np.asarray(frame_t_s, float)
        if n_cyc:
            # the cycle that holds t (the first one before it starts, the last one after)
            j = np.clip(np.searchsorted(cycle_starts_s, t, side="right") - 1, 0, n_cyc - 1)
        else:
            j = np.zeros(len(t), np.int64)
        frac = cyc_frac[j] * (1.0 + 0.05 * rng.standard_normal((len(t), 5)))
        frac = np.clip(frac, 0.0, None)
        frac /= frac.sum(axis=1, keepdims=True)
        # exposure: slow variation plus auto-exposure steps
        per = rng.uniform(15.0, 40.0)
        gain = 1.0 + 0.35 * np.sin(2 * np.pi * t / per + rng.uniform(0, 6.3))
        for t_step in rng.uniform(0.0, max(t.max(initial=1.0), 1.0), 3):
            gain *= np.where(t >= t_step, rng.uniform(0.8, 1.25), 1.0)
        temp_k = float(rng.uniform(2800.0, 3300.0))
        # rail-head centre: slow sway plus a random walk, within +-15 % of the width
        walk = np.cumsum(rng.standard_normal(len(t))) * 0.004 * w
        walk -= np.linspace(walk[0] if len(walk) else 0, walk[-1] if len(walk) else 0, len(t))
        centre = (w / 2 + 0.10 * w * np.sin(2 * np.pi * t / rng.uniform(8.0, 20.0)
                                            + rng.uniform(0, 6.3)) + walk)
        centre = np.clip(centre, 0.35 * w, 0.65 * w)
        n_stuck = max(2, int(0.0005 * w * h))
        flat = rng.choice(w * (h - SCENE_ROW0), 2 * n_stuck, replace=False) + SCENE_ROW0 * w
        vals = np.r_[np.zeros(n_stuck), np.full(n_stuck, 65535.0)]
        return cls(cam, w, h, tuple(key), frac, gain, temp_k, centre, 0.10 * w, (flat, vals),
                   noise_scale)

    def render(self, index: int, odometer_m: float) -> np.ndarray:
        """The scene rows and dark rows of written frame ``index`` (DN, h x w, float32).

        Values are those of a 12-bit converter written into 16 bits (multiples of 16),
        as many "16-bit" cameras do; noise is a window of a per-run bank of normal
        deviates at an offset drawn per frame (deterministic, and cheap).
        """
        w, h = self.width, self.height
        off = int(np.random.default_rng(self.key + (int(index),)).integers(0, h * w))
        noise = self._noise()[off : off + h * w].reshape(h, w)
        x = np.arange(w, dtype=np.float32)
        d = (x - self.centre_px[index]) / self.half_width_px
        rail = np.clip(1.0 - d ** 2, 0.0, None) ** 0.25  # crown falls off at the edges
        stones = 0.12 * (0.75 + 0.5 * np.abs(np.sin(0.37 * x + 9.0 * odometer_m))
                         * np.abs(np.sin(0.11 * x - 3.0 * odometer_m)))
        r_rail = (self.fractions[index] @ self.endmembers).astype(np.float32)
        lamp = (36000.0 * self.gain[index] * self.lamp).astype(np.float32)
        dark = np.float32(800.0)
        img = np.full((h, w), dark, np.float32)
        sig = lamp[:, None] * (r_rail[:, None] * rail[None, :]
                               + stones[None, :] * (1.0 - rail[None, :]))
        img[SCENE_ROW0:] += sig
        sd = np.full((h, w), np.float32(30.0 ** 2))
        sd[SCENE_ROW0:] += np.float32(1.5) * sig
        img += noise * (np.float32(self.noise_scale) * np.sqrt(sd))
        np.clip(img, 0.0, 65535.0, out=img)
        img = np.floor(img / 16.0) * 16.0  # 12-bit converter
        flat, vals = self.stuck
        img.flat[flat] = vals
        return img

    def _noise(self) -> np.ndarray:
        bank = getattr(self, "_bank", None)
        if bank is None:
            rng = np.random.default_rng(self.key + (-1 % 2**31,))
            bank = rng.standard_normal(2 * self.width * self.height, dtype=np.float32)
            self._bank = bank
        return bank


def mix_names_for(cycles: list, scene: str, rng: np.random.Generator) -> list:
    """Key of :data:`CLASS_MIX` per truth cycle row (see the module docs)."""
    names = []
    for row in cycles:
        nm = row.get("class_name", "")
        if nm not in CLASS_MIX:
            nm = _BY_TABLE53.get(row.get("friction_class", ""), "High 2")
        names.append(nm)
    if scene == "layers_no_information":
        keys = list(CLASS_MIX)
        names = [keys[int(k)] for k in rng.integers(0, len(keys), len(names))]
    return names
