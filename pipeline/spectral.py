"""Friction from the spectral cameras: frame features, curve features, a classifier.

Thesis 5.4.3: the VIS (camera 2) and NIR (camera 3) cameras film the rail head so
that spectra may be correlated with the Table 5.3 friction classes.  This module turns
their frames into features, trains and evaluates a classifier on the campaign's own
measured classes, and applies it to every frame.

Frame layout (decided from the data, per run and camera)
-------------------------------------------------------
An imaging spectrograph frame has one spatial axis and one spectral axis.  The
pipeline assumes columns = position across the track and rows = wavelength (the
orientation of the TriSpec recorder's frames as the simulator writes them; a camera
mounted the other way round needs a transposition, which the rail-head contrast test
below would reveal: no rail head would be found).  From up to ``LAYOUT_FRAMES`` frames
of the run it classifies rows and pixels:

* *code rows*: rows where >= 90 % of the pixels sit at 0 or at full scale in every
  sample frame (an overlaid frame code, as the recorder writes): ignored;
* *dark rows*: rows without spatial structure (the spread of their smoothed column
  profile below 5 noise units) and darker than the median row: sensor rows under the
  slit mask.  Their median is the *dark level* subtracted from every frame; without
  such rows the dark level is 0 and a note says so;
* *dead pixels*: pixels at 0 or full scale in the median of the sample frames, or
  constant over >= 8 sample frames while the other pixels of their row vary: left
  out of every mean;
* *scene rows*: the rest, split into ``n_bands`` contiguous bands of equal row count.

Rail head (per frame, tolerant to drift): the column profile (mean over the scene
rows, dark subtracted, 5-column box smoothed) is thresholded half-way between its
10th and 90th percentiles; the longest run above threshold is the rail head.  Its
inner 70 % gives the rail spectrum; columns more than a quarter of the rail width
away from it give the background.  A frame whose profile contrast
``(p90 - p10) / p10`` is below ``MIN_CONTRAST`` or whose rail run is narrower than
``MIN_RAIL_PX`` has no rail head: its features are NaN.

Normalisation ("white"): the band features are ``log(rail / background)`` of each
band.  The ballast beside the rail is seen through the same lamp, exposure and
optics, so the ratio cancels the lamp spectrum, its drift and every exposure change;
what remains is the rail-head reflectance relative to grey stones.  This is the white
reference the data allow: the recorder carries no white tile.  Absolute levels are
never used as features.

Curve features: the median over the frames of the cycle (``frame2_start..stop``,
``frame3_start..stop``) of every band feature, per camera.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from .. import __version__
from ..atomic import atomic_write_text
from ..ingest.spectral import iter_segment_frames, read_frame_log, spectral_camera

__all__ = [
    "CLASSES",
    "CAMERAS",
    "FrameLayout",
    "SpectralModel",
    "SpectralError",
    "curve_features",
    "evaluate",
    "fit_model",
    "frame_features",
    "frame_layout",
    "check_out_matches",
    "load_model",
    "model_warning",
    "refuse_inside",
    "run_frame_features",
    "save_model",
    "training_set",
]

CLASSES: tuple[str, ...] = ("low", "medium", "high")
CAMERAS = {2: "vis", 3: "nir"}
N_BANDS = 12
LAYOUT_FRAMES = 16
MIN_CONTRAST = 0.15
MIN_RAIL_PX = 8
FEATURE_VERSION = 1
FULL = 65535


class SpectralError(ValueError):
    """Spectral training or prediction cannot proceed (the message says why)."""


# ----------------------------------------------------------------------------- frames
@dataclasses.dataclass(frozen=True)
class FrameLayout:
    """Rows and pixels of one camera's frames (see the module docs)."""

    scene_rows: np.ndarray  # int indices of the scene rows
    band_starts: np.ndarray  # start of each band within scene_rows
    good: np.ndarray  # (n_scene_rows, w) float32: 1 good pixel, 0 dead
    dark: float
    notes: tuple


def frame_layout(sample: np.ndarray, n_bands: int = N_BANDS) -> FrameLayout:
    """Decide the frame layout from sample frames ``(n, h, w)`` uint16."""
    s = np.asarray(sample)
    if s.ndim != 3 or s.shape[0] < 1:
        raise SpectralError("frame_layout needs a stack of frames (n, h, w).")
    n, h, w = s.shape
    notes = []
    sat = (s == 0) | (s >= FULL)
    code = (sat.mean(axis=2) >= 0.9).all(axis=0)
    med = np.median(s, axis=0).astype(np.float32)
    dead = (med <= 0) | (med >= FULL)
    if n >= 8:
        # constant while the other pixels of its row vary (noise-free rows are fine)
        rng_t = s.max(axis=0).astype(np.int64) - s.min(axis=0)
        dead |= (rng_t == 0) & (np.median(rng_t, axis=1) > 0)[:, None]
    mean = s.mean(axis=0)
    k = 9
    cs = np.cumsum(np.pad(mean, ((0, 0), (1, 0))), axis=1)
    smooth = (cs[:, k:] - cs[:, :-k]) / k
    spread = np.percentile(smooth, 95, axis=1) - np.percentile(smooth, 5, axis=1)
    dx = np.diff(s[:, :, ::2].astype(np.float32), axis=2)
    noise = 1.4826 * np.median(np.abs(dx - np.median(dx, axis=2, keepdims=True)),
                               axis=(0, 2)) / math.sqrt(2)
    noise_mean = np.maximum(noise, 1.0) / math.sqrt(n * k)
    level = np.median(med, axis=1)
    cand = ~code
    dark_rows = cand & (spread < 5 * noise_mean) & (level < np.median(level[cand]))
    if dark_rows.any():
        vals = med[dark_rows][~dead[dark_rows]]
        dark = float(np.median(vals if vals.size else med[dark_rows]))
    else:
        dark = 0.0
        notes.append("no dark rows found: dark level taken as 0")
    scene = np.nonzero(cand & ~dark_rows)[0]
    if len(scene) < n_bands:
        raise SpectralError(f"only {len(scene)} scene rows in {h} x {w} frames; "
                            f"{n_bands} bands need at least as many.")
    starts = (np.arange(n_bands) * len(scene)) // n_bands
    good = (~dead[scene]).astype(np.float32)
    if code.any():
        notes.append(f"{int(code.sum())} code rows ignored")
    if dead.any():
        notes.append(f"{int(dead[scene].sum())} dead pixels left out")
    return FrameLayout(scene, starts, good, dark, tuple(notes))


def _longest_run(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """First and last column of the longest True run of every row (-1 if none)."""
    n, w = mask.shape
    m = mask.astype(np.int64)
    start = m & ~np.pad(m, ((0, 0), (1, 0)))[:, :-1]
    lab = np.cumsum(start, axis=1) * m  # run number, 0 outside runs
    glob = lab + np.arange(n)[:, None] * (w + 1)
    lengths = np.bincount(glob.ravel(), minlength=n * (w + 1)).reshape(n, w + 1)
    lengths[:, 0] = 0
    best = lengths.argmax(axis=1)
    inrun = (lab == best[:, None]) & (best[:, None] > 0)
    has = inrun.any(axis=1)
    first = np.where(has, inrun.argmax(axis=1), -1)
    last = np.where(has, w - 1 - inrun[:, ::-1].argmax(axis=1), -1)
    return first, last


def frame_features(frames: np.ndarray, layout: FrameLayout) -> dict:
    """Band features of frames ``(n, h, w)``: ``log(rail / background)`` per band.

    Returns
    -------
    dict
        ``features`` (n, n_bands) float (NaN where no rail head was found),
        ``centre_px`` and ``width_px`` of the rail head (NaN likewise) and
        ``contrast`` of the column profile.
    """
    f = np.asarray(frames)
    n, h, w = f.shape
    g = f[:, layout.scene_rows, :].astype(np.float32)
    g -= np.float32(layout.dark)
    g *= layout.good
    bands = np.add.reduceat(g, layout.band_starts, axis=1)  # (n, B, w)
    cnt = np.add.reduceat(layout.good, layout.band_starts, axis=0)  # (B, w)
    prof = bands.sum(axis=1) / np.maximum(cnt.sum(axis=0), 1.0)
    k = 5
    cs = np.cumsum(np.pad(prof, ((0, 0), (k // 2 + 1, k // 2)), mode="edge"), axis=1)
    ps = (cs[:, k:] - cs[:, :-k]) / k
    lo, hi = np.percentile(ps, [10, 90], axis=1)
    contrast = (hi - lo) / np.maximum(np.abs(lo), 1.0)
    a, b = _longest_run(ps > ((lo + hi) / 2)[:, None])
    width = (b - a + 1).astype(float)
    ok = (a >= 0) & (contrast >= MIN_CONTRAST) & (width >= MIN_RAIL_PX)
    x = np.arange(w)[None, :]
    inner_lo, inner_hi = a + 0.15 * width, b - 0.15 * width
    rail_m = ((x >= inner_lo[:, None]) & (x <= inner_hi[:, None])).astype(np.float32)
    bg_m = ((x < (a - 0.25 * width)[:, None]) | (x > (b + 0.25 * width)[:, None]))
    bg_m = bg_m.astype(np.float32)
    rail = np.einsum("nbw,nw->nb", bands, rail_m) / np.maximum(rail_m @ cnt.T, 1.0)
    bg = np.einsum("nbw,nw->nb", bands, bg_m) / np.maximum(bg_m @ cnt.T, 1.0)
    ok &= (rail_m.sum(1) > 0) & (bg_m.sum(1) > 0)
    with np.errstate(invalid="ignore", divide="ignore"):
        feat = np.log(np.maximum(rail, 1.0) / np.maximum(bg, 1.0))
    feat[~ok] = np.nan
    centre = np.where(ok, (a + b) / 2.0, np.nan)
    return {"features": feat, "centre_px": centre, "width_px": np.where(ok, width, np.nan),
            "contrast": contrast}


def _cache_key(run_path: Path, camera: int, n_bands: int) -> str:
    """Identity of the inputs of a camera's frame features (sizes and mtimes)."""
    parts = [f"v{FEATURE_VERSION}", f"b{n_bands}"]
    for p in [Path(run_path) / f"{camera}.log",
              *sorted((Path(run_path) / str(camera)).glob("*.avi"))]:
        try:
            st = p.stat()
            parts.append(f"{p.name}:{st.st_size}:{st.st_mtime_ns}")
        except OSError:
            parts.append(f"{p.name}:absent")
    return "|".join(parts)


def refuse_inside(path: Path, roots, what: str) -> None:
    """Raise :class:`SpectralError` if ``path`` is, lies inside or contains one of the
    campaign directories ``roots`` (symbolic links resolved on both sides): nothing is
    ever written into a raw campaign.
    """
    p = Path(path).resolve()
    for r in roots:
        c = Path(r).resolve()
        if p == c or c in p.parents or p in c.parents:
            raise SpectralError(f"refusing to write {what} {path} (resolves to {p}): it "
                                f"lies inside the campaign {r} (or is or contains it); "
                                "nothing is written into a campaign.")


def cached_frame_features(run_path: Path, camera: int, cache_file: Path | None,
                          n_bands: int = N_BANDS, notes: list | None = None,
                          campaign: Path | None = None) -> dict | None:
    """:func:`run_frame_features` of every frame, kept in ``cache_file`` (an ``.npz``
    outside the campaign) and reused while the log and segments are unchanged (same
    sizes and modification times).  The cache holds plain arrays (no pickle).  The
    cache file is never written inside ``campaign`` (nor inside ``run_path``): the
    resolved path is checked before writing (:func:`refuse_inside`).
    """
    notes = notes if notes is not None else []
    if cache_file is not None:
        refuse_inside(cache_file, [run_path] + ([campaign] if campaign is not None else []),
                      "the feature cache")
    key = _cache_key(run_path, camera, n_bands)
    if cache_file is not None and Path(cache_file).is_file():
        try:
            with np.load(cache_file, allow_pickle=False) as z:
                if str(z["key"]) == key:
                    if z["numbers"].size == 0 and bool(z["absent"]):
                        return None
                    notes.extend(str(t) for t in z["notes"])
                    return {k: z[k] for k in ("numbers", "utc_ns", "features", "centre_px")}
        except (OSError, ValueError, KeyError):
            pass
    rn = []
    d = run_frame_features(run_path, camera, None, n_bands, rn)
    notes.extend(rn)
    if cache_file is not None:
        from ..atomic import atomic_open

        Path(cache_file).parent.mkdir(parents=True, exist_ok=True)
        e = np.empty(0)
        arrays = d if d is not None else {"numbers": e, "utc_ns": e, "features": e,
                                          "centre_px": e}
        with atomic_open(cache_file, "wb") as fh:
            np.savez(fh, key=np.array(key), absent=np.array(d is None),
                     notes=np.array(rn, dtype=str), **arrays)
    return d


def run_frame_features(run_path: Path, camera: int, wanted_numbers=None,
                       n_bands: int = N_BANDS, notes: list | None = None) -> dict | None:
    """Features of the frames of one camera of one run.

    Parameters
    ----------
    run_path : Path
        The raw run directory (read only).
    camera : int
        2 or 3.
    wanted_numbers : array-like or None
        Frame numbers to compute (``None``: every frame of the log).
    n_bands : int
        Bands per frame.
    notes : list or None
        Receives what was missing or unusual.

    Returns
    -------
    dict or None
        ``numbers``, ``utc_ns`` (n,), ``features`` (n, n_bands) (NaN for frames without
        picture or rail head), ``centre_px``; ``None`` if the camera has no log or no
        video at all.
    """
    notes = notes if notes is not None else []
    log = read_frame_log(run_path, camera)
    video = spectral_camera(run_path, camera)
    if log is None:
        notes.append(f"camera {camera}: no frame log")
        return None
    if video is None or not video.segments:
        notes.append(f"camera {camera}: no video segments")
        return None
    sel = np.arange(len(log.numbers))
    if wanted_numbers is not None:
        sel = np.nonzero(np.isin(log.numbers, np.asarray(wanted_numbers, np.int64)))[0]
    numbers, written, utc = log.numbers[sel], log.written[sel], log.utc_ns[sel]
    feat = np.full((len(sel), n_bands), np.nan)
    centre = np.full(len(sel), np.nan)
    order = np.argsort(written)
    pos_of = dict(zip(written[order].tolist(), order.tolist(), strict=True))
    layout = None
    pending = []
    for ids, frames in iter_segment_frames(video, written[order] if len(sel) else
                                           np.empty(0, np.int64), notes=notes):
        if layout is None:
            pending.append((ids, frames))
            if sum(len(p[0]) for p in pending) < LAYOUT_FRAMES:
                continue
            sample = np.concatenate([p[1] for p in pending])[:LAYOUT_FRAMES]
            layout = frame_layout(sample, n_bands)
            notes.extend(f"camera {camera}: {t}" for t in layout.notes)
            todo, pending = pending, []
        else:
            todo = [(ids, frames)]
        for i_, fr in todo:
            r = frame_features(fr, layout)
            idx = [pos_of[int(k)] for k in i_]
            feat[idx] = r["features"]
            centre[idx] = r["centre_px"]
    if layout is None and pending:
        sample = np.concatenate([p[1] for p in pending])
        layout = frame_layout(sample, n_bands)
        for i_, fr in pending:
            r = frame_features(fr, layout)
            idx = [pos_of[int(k)] for k in i_]
            feat[idx] = r["features"]
            centre[idx] = r["centre_px"]
    n_bad = int(np.isnan(feat[:, 0]).sum())
    if n_bad:
        notes.append(f"camera {camera}: {n_bad} of {len(sel)} frames without picture or "
                     "rail head")
    return {"numbers": numbers, "utc_ns": utc, "features": feat, "centre_px": centre}


def feature_names(cameras, n_bands: int = N_BANDS) -> list:
    """Names of the curve/frame feature columns, e.g. ``vis_b00``."""
    return [f"{CAMERAS[c]}_b{i:02d}" for c in cameras for i in range(n_bands)]


def curve_features(rows: pd.DataFrame, per_camera: dict, n_bands: int = N_BANDS
                   ) -> pd.DataFrame:
    """Median band features over the frames of each cycle of one run.

    ``rows`` are the run's classifier rows; ``per_camera`` maps camera -> the output
    of :func:`run_frame_features`.  Returns one row per classifier row (same index)
    with the feature columns of :func:`feature_names` for cameras 2 and 3 (NaN where
    a camera has no usable frame in the cycle) and ``n_frames_vis`` / ``n_frames_nir``.
    """
    out = pd.DataFrame(index=rows.index)
    for cam, tag in CAMERAS.items():
        names = feature_names([cam], n_bands)
        vals = np.full((len(rows), n_bands), np.nan)
        nfr = np.zeros(len(rows), np.int64)
        d = per_camera.get(cam)
        if d is not None and len(d["numbers"]) and f"frame{cam}_start" in rows.columns:
            a = pd.to_numeric(rows.get(f"frame{cam}_start"), errors="coerce").to_numpy()
            b = pd.to_numeric(rows.get(f"frame{cam}_stop"), errors="coerce").to_numpy()
            lo = np.searchsorted(d["numbers"], np.nan_to_num(a, nan=-1), side="left")
            hi = np.searchsorted(d["numbers"], np.nan_to_num(b, nan=-2), side="right")
            for i in range(len(rows)):  # one slice per cycle (not per sample)
                if np.isfinite(a[i]) and hi[i] > lo[i]:
                    blk = d["features"][lo[i]:hi[i]]
                    good = ~np.isnan(blk[:, 0])
                    nfr[i] = int(good.sum())
                    if nfr[i]:
                        vals[i] = np.median(blk[good], axis=0)
        for j, nm in enumerate(names):
            out[nm] = vals[:, j]
        out[f"n_frames_{tag}"] = nfr
    return out


def _run_dirs(campaign: Path) -> dict:
    from ..ingest.campaign import discover_campaign

    camp = discover_campaign(campaign)
    return {(r.night, r.run): r.path for r in camp.runs}


def read_classifier(out_dir: Path) -> pd.DataFrame:
    """``OUT/classifier.csv`` with text ids (night, run) kept as text."""
    path = Path(out_dir) / "classifier.csv"
    if not path.is_file():
        raise SpectralError(f"{path}: no classifier.csv; run `trispec-process run` first.")
    df = pd.read_csv(path, dtype={"night": str, "run": str, "curve_id": str},
                     keep_default_na=False, na_values=[""])
    for col in ("night", "run", "friction_class", "valid"):
        if col not in df.columns:
            raise SpectralError(f"{path}, line 1: column {col!r} missing.")
    return df


def cache_path(out_dir: Path, night: str, run: str, camera: int) -> Path:
    """Where the frame features of a run's camera are cached inside OUT."""
    return Path(out_dir) / "spectral" / "cache" / night / run / f"camera{camera}.npz"


def training_set(pairs, n_bands: int = N_BANDS, notes: list | None = None,
                 use_cache: bool = True) -> pd.DataFrame:
    """Curve features and labels of the valid curves of processed campaigns.

    Parameters
    ----------
    pairs : iterable of (Path, Path)
        (raw campaign, its processed OUT).
    n_bands : int
    notes : list or None
    use_cache : bool
        Compute the features of every frame of each run once and keep them in
        ``OUT/spectral/cache`` (:func:`cached_frame_features`), so that
        ``spectra predict`` does not decode the segments again; ``False``: decode
        only the frames of the valid cycles and keep nothing.

    Returns
    -------
    pandas.DataFrame
        ``campaign``, ``curve_id``, ``night`` (the group: ``campaign:night``),
        ``friction_class``, ``cof_half_slip``, ``start_utc``, ``lat``, ``lon`` and the
        features of :func:`curve_features`.
    """
    from .stats import is_true

    notes = notes if notes is not None else []
    pairs = list(pairs)
    parts = []
    for campaign, out_dir in pairs:
        campaign, out_dir = Path(campaign), Path(out_dir)
        df = read_classifier(out_dir)
        valid = df[df["valid"].map(is_true) & df["friction_class"].isin(CLASSES)]
        runs = _run_dirs(campaign)
        for (night, run), rows in valid.groupby(["night", "run"], sort=True):
            path = runs.get((str(night), str(run)))
            if path is None:
                notes.append(f"{night}/{run}: in classifier.csv but not in {campaign}")
                continue
            per = {}
            for cam in CAMERAS:
                if use_cache:
                    rn = []
                    per[cam] = cached_frame_features(path, cam, cache_path(out_dir, night, run,
                                                                           cam), n_bands, rn,
                                                     campaign)
                    notes.extend(f"{night}/{run}: {t}" for t in rn)
                    continue
                wanted = []
                a = pd.to_numeric(rows.get(f"frame{cam}_start"), errors="coerce")
                b = pd.to_numeric(rows.get(f"frame{cam}_stop"), errors="coerce")
                for x, y in zip(a, b, strict=True):
                    if np.isfinite(x) and np.isfinite(y):
                        wanted.append(np.arange(int(x), int(y) + 1))
                if not wanted:
                    continue
                rn = []
                per[cam] = run_frame_features(path, cam, np.concatenate(wanted), n_bands, rn)
                notes.extend(f"{night}/{run}: {t}" for t in rn)
            feats = curve_features(rows, {k: v for k, v in per.items() if v is not None},
                                   n_bands)
            keep = rows[["curve_id", "friction_class", "cof_half_slip", "start_utc",
                         "lat", "lon"]].copy()
            keep.insert(0, "night", f"{campaign.name}:{night}" if len(pairs) > 1 else night)
            keep.insert(0, "campaign", str(campaign))
            parts.append(pd.concat([keep, feats], axis=1))
    if not parts:
        raise SpectralError("no valid curve with a friction class in the given OUT folders.")
    return pd.concat(parts, ignore_index=True)


def usable_features(ds: pd.DataFrame, n_bands: int = N_BANDS) -> list:
    """Feature columns of the cameras that give features for >= half of the curves."""
    cols = []
    for cam in CAMERAS:
        names = feature_names([cam], n_bands)
        if ds[names[0]].notna().mean() >= 0.5:
            cols += names
    if not cols:
        raise SpectralError("no camera gives spectral features for half of the curves "
                            "(no spectral video, or no rail head found).")
    return cols


# ----------------------------------------------------------------------------- model
def _classifier(n_train: int, n_features: int):
    """Scaling -> PCA -> multinomial logistic regression (why: see SpectralModel)."""
    from sklearn.decomposition import PCA
    from sklearn.linear_model import LogisticRegression
    from sklearn.pipeline import Pipeline
    from sklearn.preprocessing import StandardScaler

    k = max(1, min(6, n_features, n_train - 1))
    return Pipeline([("scale", StandardScaler()), ("pca", PCA(n_components=k)),
                     ("clf", LogisticRegression(C=1.0, solver="newton-cholesky",
                                                   max_iter=200))])


def _regressor(n_train: int, n_features: int):
    from sklearn.decomposition import PCA
    from sklearn.linear_model import Ridge
    from sklearn.pipeline import Pipeline
    from sklearn.preprocessing import StandardScaler

    k = max(1, min(6, n_features, n_train - 1))
    return Pipeline([("scale", StandardScaler()), ("pca", PCA(n_components=k)),
                     ("reg", Ridge(alpha=1.0))])


def _fit_pair(X, y, cof):
    """Fit classifier and regressor; one class in training: constant prior model."""
    from sklearn.dummy import DummyClassifier

    if len(np.unique(y)) < 2:
        clf = DummyClassifier(strategy="prior").fit(X, y)
    else:
        clf = _classifier(len(y), X.shape[1]).fit(X, y)
    ok = np.isfinite(cof)
    reg = _regressor(int(ok.sum()), X.shape[1]).fit(X[ok], cof[ok]) if ok.sum() >= 3 else None
    return clf, reg


def _proba(clf, X) -> np.ndarray:
    """Probabilities over :data:`CLASSES` (zero for classes the model never saw)."""
    p = clf.predict_proba(X)
    out = np.zeros((len(X), len(CLASSES)))
    for j, c in enumerate(clf.classes_):
        out[:, CLASSES.index(c)] = p[:, j]
    return out


def _cv_predict(X, y, cof, groups):
    from sklearn.model_selection import GroupKFold, LeaveOneGroupOut

    ng = len(np.unique(groups))
    splitter = LeaveOneGroupOut() if ng <= 10 else GroupKFold(n_splits=5)
    proba = np.zeros((len(y), len(CLASSES)))
    cof_pred = np.full(len(y), np.nan)
    prior = np.zeros((len(y), len(CLASSES)))
    majority = np.empty(len(y), object)
    cof_mean = np.full(len(y), np.nan)
    folds = []
    for tr, te in splitter.split(X, y, groups):
        assert not set(groups[tr]) & set(groups[te])  # no test night in training
        clf, reg = _fit_pair(X[tr], y[tr], cof[tr])
        proba[te] = _proba(clf, X[te])
        if reg is not None:
            cof_pred[te] = reg.predict(X[te])
        freq = np.array([(y[tr] == c).mean() for c in CLASSES])
        prior[te] = freq
        majority[te] = CLASSES[int(freq.argmax())]
        cof_mean[te] = np.nanmean(cof[tr])
        folds.append({"test_groups": sorted(set(groups[te].tolist())), "n_train": len(tr),
                      "n_test": len(te)})
    return proba, cof_pred, prior, majority, cof_mean, folds


def _brier(p, y) -> float:
    onehot = (np.asarray(y)[:, None] == np.array(CLASSES)[None, :]).astype(float)
    return float(np.mean(np.sum((p - onehot) ** 2, axis=1)))


def _reliability(p, y, n_bins: int = 5) -> list:
    conf = p.max(axis=1)
    pred = np.array(CLASSES)[p.argmax(axis=1)]
    hit = pred == np.asarray(y)
    edges = np.linspace(1.0 / len(CLASSES), 1.0, n_bins + 1)
    b = np.clip(np.searchsorted(edges, conf, side="right") - 1, 0, n_bins - 1)
    out = []
    for i in range(n_bins):
        m = b == i
        out.append({"lo": round(float(edges[i]), 4), "hi": round(float(edges[i + 1]), 4),
                    "n": int(m.sum()),
                    "mean_confidence": float(conf[m].mean()) if m.any() else None,
                    "accuracy": float(hit[m].mean()) if m.any() else None})
    return out


def _bacc(y, pred) -> float:
    """Balanced accuracy over the classes present in ``y`` (a predicted class absent
    from ``y`` counts as an error, without sklearn's warning).
    """
    import warnings

    from sklearn.metrics import balanced_accuracy_score

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return float(balanced_accuracy_score(y, pred))


def evaluate(ds: pd.DataFrame, features: list, n_permutations: int = 50,
             seed: int = 0) -> dict:
    """Cross-validation grouped by night, against baselines, with a permutation test.

    Every fold leaves whole nights out (``LeaveOneGroupOut`` up to 10 nights, else
    ``GroupKFold(5)``): no curve of a test night is in training.  Reported on the
    pooled out-of-fold predictions: balanced accuracy and confusion matrix (rows true,
    columns predicted, order :data:`CLASSES`) of the model, of the majority class of
    each fold's training set and (expected value) of guessing from its class priors;
    multi-class Brier score of the model and of the prior probabilities; a
    reliability table of the top probability; the permutation p-value of the balanced
    accuracy (labels shuffled across curves, the same folds, ``n_permutations``
    times); for ``cof_half_slip`` the MAE of the regression and of the training mean.
    ``chance_level`` is true when the p-value is >= 0.05: the spectra then do not
    tell the classes apart better than chance on this data.
    """
    from sklearn.metrics import confusion_matrix

    groups = ds["night"].astype(str).to_numpy()
    ng = len(np.unique(groups))
    if ng < 2:
        return {"possible": False, "reason": f"one night only ({groups[0]}): grouped "
                "cross-validation needs curves of at least two nights", "n_curves": len(ds)}
    X = ds[features].to_numpy(float)
    y = ds["friction_class"].astype(str).to_numpy()
    cof = pd.to_numeric(ds["cof_half_slip"], errors="coerce").to_numpy(float)
    proba, cof_pred, prior, majority, cof_mean, folds = _cv_predict(X, y, cof, groups)
    pred = np.array(CLASSES)[proba.argmax(axis=1)]
    present = [c for c in CLASSES if (y == c).any()]
    # expected balanced accuracy of guessing from the training priors
    exp_recall = [float(prior[y == c, CLASSES.index(c)].mean()) for c in present]
    bacc = _bacc(y, pred)
    rng = np.random.default_rng(seed)
    perm = []
    for _ in range(int(n_permutations)):
        yp = rng.permutation(y)
        pp = _cv_predict(X, yp, cof, groups)[0]
        perm.append(_bacc(yp, np.array(CLASSES)[pp.argmax(axis=1)]))
    p_value = (1 + sum(b >= bacc for b in perm)) / (1 + len(perm)) if perm else None
    ok = np.isfinite(cof) & np.isfinite(cof_pred)
    cm = confusion_matrix(y, pred, labels=list(CLASSES)).tolist()
    return {
        "possible": True,
        "scheme": "LeaveOneGroupOut (nights)" if ng <= 10 else "GroupKFold(5) by night",
        "n_curves": int(len(y)), "n_nights": int(ng), "folds": folds,
        "class_counts": {c: int((y == c).sum()) for c in CLASSES},
        "balanced_accuracy": bacc,
        "confusion_matrix": cm,
        "baseline_majority": {
            "balanced_accuracy": _bacc(y, majority.astype(str)),
            "confusion_matrix": confusion_matrix(y, majority.astype(str),
                                                 labels=list(CLASSES)).tolist()},
        "baseline_prior": {"expected_balanced_accuracy": float(np.mean(exp_recall)),
                           "brier": _brier(prior, y)},
        "chance_balanced_accuracy": 1.0 / len(present),
        "brier": _brier(proba, y),
        "reliability": _reliability(proba, y),
        "permutation": {"n": len(perm), "p_value": p_value,
                        "balanced_accuracy_mean": float(np.mean(perm)) if perm else None},
        "chance_level": bool(p_value is None or p_value >= 0.05),
        "cof_half_slip": {
            "n": int(ok.sum()),
            "mae": float(np.mean(np.abs(cof_pred[ok] - cof[ok]))) if ok.any() else None,
            "mae_baseline_mean": float(np.mean(np.abs(cof_mean[ok] - cof[ok])))
            if ok.any() else None},
    }


@dataclasses.dataclass
class SpectralModel:
    """A fitted spectral friction model and what it was made from.

    The model: standardisation, PCA to at most 6 components, multinomial logistic
    regression (``C = 1``) for ``friction_class``; the same scaling and PCA with a
    ridge regression (``alpha = 1``) for ``cof_half_slip``.  Why: a campaign gives
    tens to a few hundred valid curves and 12-24 strongly correlated band features;
    PCA removes the collinearity, a linear model on few components cannot memorise
    nights, logistic regression gives probabilities that are reasonably calibrated
    without a separate calibration step (checked by the Brier score and reliability
    table), and every fitted parameter is a plain array, so the model is stored as
    JSON and loaded without executing anything (no pickle).
    """

    classifier: object
    regressor: object
    features: list
    n_bands: int
    provenance: dict
    evaluation: dict
    source: str = ""  # the file it was loaded from ("" when fitted in this process)

    def predict(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Class, probabilities over :data:`CLASSES` and COF for rows of ``X``.

        Rows with a NaN feature get class ``""``, NaN probabilities and COF.
        """
        X = np.asarray(X, float)
        ok = np.isfinite(X).all(axis=1)
        proba = np.full((len(X), len(CLASSES)), np.nan)
        cof = np.full(len(X), np.nan)
        cls = np.full(len(X), "", object)
        if ok.any():
            proba[ok] = _proba(self.classifier, X[ok])
            cls[ok] = np.array(CLASSES)[proba[ok].argmax(axis=1)]
            if self.regressor is not None:
                cof[ok] = self.regressor.predict(X[ok])
        return cls, proba, cof


def fit_model(ds: pd.DataFrame, campaigns: list, n_bands: int = N_BANDS,
              n_permutations: int = 50) -> SpectralModel:
    """Evaluate (grouped CV) and fit the final model on all curves of ``ds``."""
    feats = usable_features(ds, n_bands)
    d = ds.dropna(subset=feats)
    if len(d) < 4:
        raise SpectralError(f"only {len(d)} valid curves with spectral features; "
                            "at least 4 are needed.")
    ev = evaluate(d, feats, n_permutations)
    X = d[feats].to_numpy(float)
    clf, reg = _fit_pair(X, d["friction_class"].astype(str).to_numpy(),
                         pd.to_numeric(d["cof_half_slip"], errors="coerce").to_numpy(float))
    import sklearn

    prov = {"software": f"trispec-process {__version__}", "scikit_learn": sklearn.__version__,
            "numpy": np.__version__,
            "trained_utc": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
            "campaigns": [str(c) for c in campaigns], "n_curves": int(len(d)),
            "nights": sorted(set(d["night"].astype(str))),
            "curves_without_features": int(len(ds) - len(d))}
    return SpectralModel(clf, reg, feats, n_bands, prov, ev)


# ----------------------------------------------------------------------------- JSON I/O
_FORMAT = "trispec-spectral-model"


def _arr(a):
    return np.asarray(a).tolist()


def _dump_est(est) -> dict | None:
    if est is None:
        return None
    from sklearn.dummy import DummyClassifier

    if isinstance(est, DummyClassifier):
        return {"kind": "prior", "classes": _arr(est.classes_),
                "class_prior": _arr(est.class_prior_), "n_features": int(est.n_features_in_)}
    sc, pca, last = est.named_steps["scale"], est.named_steps["pca"], est.steps[-1][1]
    d = {"scale": {"mean": _arr(sc.mean_), "scale": _arr(sc.scale_), "var": _arr(sc.var_),
                   "n_samples_seen": int(sc.n_samples_seen_)},
         "pca": {"mean": _arr(pca.mean_), "components": _arr(pca.components_),
                 "explained_variance": _arr(pca.explained_variance_),
                 "explained_variance_ratio": _arr(pca.explained_variance_ratio_),
                 "singular_values": _arr(pca.singular_values_),
                 "noise_variance": float(pca.noise_variance_)},
         "n_features": int(sc.n_features_in_)}
    if est.steps[-1][0] == "clf":
        d.update(kind="logistic", classes=_arr(last.classes_), coef=_arr(last.coef_),
                 intercept=_arr(last.intercept_), C=float(last.C))
    else:
        d.update(kind="ridge", coef=_arr(last.coef_), intercept=float(last.intercept_),
                 alpha=float(last.alpha))
    return d


def _load_est(d: dict | None, where: str):
    if d is None:
        return None
    from sklearn.dummy import DummyClassifier

    try:
        kind = d["kind"]
        nf = int(d["n_features"])
        if kind == "prior":
            est = DummyClassifier(strategy="prior")
            est.classes_ = np.array(d["classes"], dtype=object)
            est.class_prior_ = np.array(d["class_prior"], float)
            est.n_classes_ = len(est.classes_)
            est.n_outputs_ = 1
            est._strategy = "prior"
            est.n_features_in_ = nf
            est.sparse_output_ = False
            est.output_2d_ = False
            return est
        sc_d, pca_d = d["scale"], d["pca"]
        if kind == "logistic":
            est = _classifier(10**6, nf)
        elif kind == "ridge":
            est = _regressor(10**6, nf)
        else:
            raise SpectralError(f"{where}: unknown estimator kind {kind!r}.")
        sc, pca, last = est.named_steps["scale"], est.named_steps["pca"], est.steps[-1][1]
        sc.mean_ = np.array(sc_d["mean"], float)
        sc.scale_ = np.array(sc_d["scale"], float)
        sc.var_ = np.array(sc_d["var"], float)
        sc.n_samples_seen_ = int(sc_d["n_samples_seen"])
        sc.n_features_in_ = nf
        comp = np.array(pca_d["components"], float)
        pca.components_ = comp
        pca.n_components_ = comp.shape[0]
        pca.n_components = comp.shape[0]
        pca.mean_ = np.array(pca_d["mean"], float)
        pca.explained_variance_ = np.array(pca_d["explained_variance"], float)
        pca.explained_variance_ratio_ = np.array(pca_d["explained_variance_ratio"], float)
        pca.singular_values_ = np.array(pca_d["singular_values"], float)
        pca.noise_variance_ = float(pca_d["noise_variance"])
        pca.n_features_in_ = nf
        pca.n_samples_ = sc.n_samples_seen_
        last.n_features_in_ = comp.shape[0]
        if kind == "logistic":
            last.classes_ = np.array(d["classes"], dtype=object)
            last.coef_ = np.array(d["coef"], float)
            last.intercept_ = np.array(d["intercept"], float)
            last.n_iter_ = np.array([0])
        else:
            last.coef_ = np.array(d["coef"], float)
            last.intercept_ = float(d["intercept"])
        shapes_ok = (sc.mean_.shape == (nf,) and comp.shape[1] == nf
                     and last.coef_.shape[-1] == comp.shape[0])
        if not shapes_ok:
            raise SpectralError(f"{where}: inconsistent array shapes.")
        return est
    except KeyError as exc:
        raise SpectralError(f"{where}: incomplete estimator, key {exc.args[0]!r} "
                            "missing.") from None
    except (TypeError, ValueError, AttributeError) as exc:
        if isinstance(exc, SpectralError):
            raise
        raise SpectralError(f"{where}: malformed estimator ({exc!r}).") from None


def model_to_dict(m: SpectralModel) -> dict:
    """The JSON document of a model (format ``trispec-spectral-model`` v1)."""
    return {"format": _FORMAT, "format_version": 1,
            "feature_definition": {
                "version": FEATURE_VERSION, "n_bands": m.n_bands, "columns": m.features,
                "description": "per camera (vis = camera 2, nir = camera 3): scene rows "
                               "split into n_bands equal bands; log(rail / background) "
                               "per band, dark level subtracted; curve value = median "
                               "over the cycle's frames (trispec.pipeline.spectral)"},
            "classes": list(CLASSES),
            "classifier": _dump_est(m.classifier), "regressor": _dump_est(m.regressor),
            "provenance": m.provenance, "evaluation": m.evaluation}


def save_model(m: SpectralModel, path: Path) -> None:
    """Write the model as JSON, atomically (floats round-trip exactly)."""
    atomic_write_text(path, json.dumps(model_to_dict(m), indent=1, allow_nan=True) + "\n")


def load_model(path: Path) -> SpectralModel:
    """Load a model written by :func:`save_model`; nothing in the file is executed.

    Every error names the file and what is missing or inconsistent: the keys of the
    document, the feature columns against ``n_bands`` and the cameras, and the number
    of features each estimator expects against the number of columns.
    """
    path = Path(path)
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise SpectralError(f"{path}: not a readable model file ({exc}).") from None
    if not isinstance(doc, dict) or doc.get("format") != _FORMAT:
        raise SpectralError(f"{path}: not a trispec spectral model (format key).")
    missing = [k for k in ("format_version", "feature_definition", "classifier",
                           "provenance", "evaluation") if k not in doc]
    if missing:
        raise SpectralError(f"{path}: incomplete spectral model, missing "
                            f"{', '.join(missing)}.")
    fd = doc["feature_definition"]
    if not isinstance(fd, dict):
        raise SpectralError(f"{path}: feature_definition is not an object.")
    missing = [k for k in ("version", "n_bands", "columns") if k not in fd]
    if missing:
        raise SpectralError(f"{path}: incomplete spectral model, feature_definition lacks "
                            f"{', '.join(missing)}.")
    if doc.get("format_version") != 1 or fd.get("version") != FEATURE_VERSION:
        raise SpectralError(f"{path}: model format or feature version not supported by "
                            f"trispec-process {__version__}.")
    try:
        n_bands, cols = int(fd["n_bands"]), [str(c) for c in fd["columns"]]
    except (TypeError, ValueError):
        raise SpectralError(f"{path}: feature_definition n_bands/columns malformed.") from None
    cams = [c for c in CAMERAS if feature_names([c], n_bands)[0] in cols]
    if not cols or cols != feature_names(cams, n_bands):
        raise SpectralError(f"{path}: feature columns {cols[:3]}... ({len(cols)}) are not "
                            f"the {n_bands} bands of camera(s) vis/nir this version computes.")
    clf = _load_est(doc.get("classifier"), f"{path}: classifier")
    if clf is None:
        raise SpectralError(f"{path}: no classifier.")
    reg = _load_est(doc.get("regressor"), f"{path}: regressor")
    for name, est in (("classifier", clf), ("regressor", reg)):
        if est is not None and int(est.n_features_in_) != len(cols):
            raise SpectralError(f"{path}: the {name} expects {int(est.n_features_in_)} "
                                f"features but the model lists {len(cols)} columns.")
    prov, ev = doc["provenance"], doc["evaluation"]
    if not isinstance(prov, dict) or not isinstance(ev, dict):
        raise SpectralError(f"{path}: provenance and evaluation must be objects.")
    return SpectralModel(clf, reg, cols, n_bands, prov, ev, str(path))


def model_warning(model: SpectralModel) -> str | None:
    """Why the model's predictions should not be trusted, or ``None``.

    A model whose grouped cross-validation could not run (one night), was not
    recorded, or whose balanced accuracy is not shown better than chance (permutation
    p >= 0.05, or no permutation test) predicts classes that mean nothing known.
    """
    ev = model.evaluation or {}
    if not ev:
        return "the model carries no evaluation: its accuracy is unknown"
    if not ev.get("possible"):
        return f"the model was not evaluated ({ev.get('reason', 'no reason given')})"
    if ev.get("chance_level"):
        p = (ev.get("permutation") or {}).get("p_value")
        if p is None:
            return ("the model is not shown better than chance: no permutation test was "
                    "run (trained with --permutations 0)")
        return (f"the model is at chance level (balanced accuracy "
                f"{ev.get('balanced_accuracy', float('nan')):.3f}, permutation p = {p:.3f}):"
                " its spectra do not separate the classes on the training nights")
    return None


def check_out_matches(campaign: Path, out_dir: Path, require_manifest: bool = True,
                      hash_limit: int = 1 << 20, notes: list | None = None) -> None:
    """Refuse an OUT that was not made from ``campaign``.

    ``OUT/manifest.json`` (written by ``trispec-process run``) holds, per run, the size
    and SHA-256 of every input file by path relative to the campaign.  Every such file
    present in ``campaign`` is compared by size, and by content hash when it is at most
    ``hash_limit`` bytes (the logs: cheap; the video segments are compared by size
    only).  Raises :class:`SpectralError` naming the first mismatching file, when no
    file of the manifest exists in the campaign, or when the manifest is missing or
    unreadable (unless ``require_manifest`` is false: then a note says it was not
    checked).
    """
    import hashlib

    notes = notes if notes is not None else []
    path = Path(out_dir) / "manifest.json"
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
        runs = doc["runs"]
        if not isinstance(runs, dict):
            raise TypeError
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, KeyError, TypeError) as exc:
        why = "missing" if isinstance(exc, FileNotFoundError) else f"unreadable ({exc!r})"
        if require_manifest:
            raise SpectralError(f"{path}: {why}, so {out_dir} cannot be checked to belong "
                                f"to {campaign}; give --no-check to train anyway.") from None
        notes.append(f"{path}: {why}; {out_dir} not checked against {campaign} (--no-check)")
        return
    root = Path(campaign)
    compared = 0
    for run_id, entry in sorted(runs.items()):
        inputs = entry.get("inputs") if isinstance(entry, dict) else None
        for rel, rec in sorted((inputs or {}).items()):
            f = root / rel
            if not isinstance(rec, dict) or not isinstance(rec.get("size"), int) \
                    or rec["size"] < 0 or not f.is_file():
                continue  # unreadable or refused when processed, or absent here
            size = f.stat().st_size
            if rec.get("size") != size:
                raise SpectralError(f"{out_dir} was not made from {campaign}: {f} has "
                                    f"{size} bytes, {path} records {rec.get('size')} "
                                    f"(run {run_id}).")
            sha = str(rec.get("sha256", ""))
            if size <= hash_limit and len(sha) == 64:
                h = hashlib.sha256(f.read_bytes()).hexdigest()
                if h != sha:
                    raise SpectralError(f"{out_dir} was not made from {campaign}: {f} "
                                        f"differs from the file {path} records (SHA-256, "
                                        f"run {run_id}).")
            compared += 1
    if compared == 0:
        raise SpectralError(f"{out_dir} was not made from {campaign}: none of the input "
                            f"files {path} records exists in the campaign.")


# ----------------------------------------------------------------------------- predict
def predict_run(run_path: Path, model: SpectralModel, notes: list | None = None,
                cache: dict | None = None, campaign: Path | None = None
                ) -> pd.DataFrame | None:
    """Predict every frame of a run (the camera of the model's first feature sets
    the frame grid; the other camera's nearest frame within 60 ms joins it).

    Returns ``utc_ns``, ``frame``, ``camera``, the features, ``predicted_class``,
    ``p_low``, ``p_medium``, ``p_high``, ``cof_half_slip_pred``; ``None`` when the
    run has no spectral video of the cameras the model needs.
    """
    notes = notes if notes is not None else []
    tags = {v: k for k, v in CAMERAS.items()}
    cams = []
    for f in model.features:
        c = tags.get(f.split("_")[0])
        if c is None:
            raise SpectralError(f"{model.source or 'the model'}: feature column {f!r} "
                                f"names no camera ({', '.join(tags)}).")
        if c not in cams:
            cams.append(c)
    cache = cache or {}
    per = {c: cached_frame_features(run_path, c, cache.get(c), model.n_bands, notes, campaign)
           for c in cams}
    if any(v is None for v in per.values()):
        return None
    base = per[cams[0]]
    df = pd.DataFrame({"utc_ns": base["utc_ns"], "frame": base["numbers"],
                       "camera": cams[0]})
    cols = {}
    for c in cams:
        d = per[c]
        names = feature_names([c], model.n_bands)
        if c == cams[0]:
            vals = d["features"]
        else:
            order = np.argsort(d["utc_ns"])
            t = d["utc_ns"][order]
            j = np.clip(np.searchsorted(t, base["utc_ns"]), 1, max(len(t) - 1, 1))
            if len(t) == 0:
                vals = np.full((len(df), model.n_bands), np.nan)
            else:
                jl = np.clip(j - 1, 0, len(t) - 1)
                jr = np.clip(j, 0, len(t) - 1)
                pick = np.where(np.abs(t[jl] - base["utc_ns"]) <= np.abs(t[jr] - base["utc_ns"]),
                                jl, jr)
                vals = d["features"][order][pick].copy()
                vals[np.abs(t[pick] - base["utc_ns"]) > 60_000_000] = np.nan
        for j_, nm in enumerate(names):
            cols[nm] = vals[:, j_]
    df = pd.concat([df, pd.DataFrame(cols)], axis=1)
    try:
        cls, proba, cof = model.predict(df[model.features].to_numpy(float))
    except ValueError as exc:
        raise SpectralError(f"{model.source or 'the model'}: cannot be applied to the "
                            f"features of {run_path}: {exc}") from None
    df["predicted_class"] = cls
    for j_, c in enumerate(CLASSES):
        df[f"p_{c}"] = proba[:, j_]
    df["cof_half_slip_pred"] = cof
    return df


def gps_track(run_path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(utc_ns, lat, lon) of the GPS fixes of a run (fix > 0), sorted; empty if none."""
    from ..ingest.readers import LogError, read_log
    from .sync import rd_to_wgs84

    path = Path(run_path) / "wissel.gpslog"
    try:
        tab = read_log(path, "gps")
    except (LogError, OSError):
        return np.empty(0, np.int64), np.empty(0), np.empty(0)
    x, y, fix = tab.values["rd_x_m"], tab.values["rd_y_m"], tab.values["fix"]
    ok = (fix > 0) & np.isfinite(x) & np.isfinite(y)
    t = tab.utc_ns[ok]
    order = np.argsort(t, kind="stable")
    lat, lon = rd_to_wgs84(x[ok][order], y[ok][order])
    return t[order], lat, lon


def positions_at(utc_ns, track, max_gap_s: float = 5.0) -> tuple[np.ndarray, np.ndarray]:
    """Interpolate (lat, lon) at ``utc_ns``; NaN in fix gaps longer than ``max_gap_s``
    and outside the fixes.
    """
    t, lat, lon = track
    q = np.asarray(utc_ns, np.int64)
    if len(t) < 2:
        return np.full(len(q), np.nan), np.full(len(q), np.nan)
    la = np.interp(q, t, lat)
    lo = np.interp(q, t, lon)
    j = np.clip(np.searchsorted(t, q), 1, len(t) - 1)
    gap = (t[j] - t[j - 1]) > max_gap_s * 1e9
    bad = gap | (q < t[0]) | (q > t[-1])
    return np.where(bad, np.nan, la), np.where(bad, np.nan, lo)


def predict_campaign(campaign: Path, out_dir: Path, model: SpectralModel,
                     notes: list | None = None) -> pd.DataFrame:
    """Predict every spectral frame of every run of ``campaign``, with positions and the
    measured class of the valid curve the frame lies in (empty elsewhere).
    """
    from .stats import is_true

    notes = notes if notes is not None else []
    try:
        cl = read_classifier(out_dir)
    except SpectralError:
        cl = None
        notes.append(f"{out_dir}: no classifier.csv; measured classes left empty")
    parts = []
    for (night, run), path in sorted(_run_dirs(Path(campaign)).items()):
        rn = []
        df = predict_run(path, model, rn,
                         {c: cache_path(out_dir, night, run, c) for c in CAMERAS}, campaign)
        notes.extend(f"{night}/{run}: {t}" for t in rn)
        if df is None:
            continue
        lat, lon = positions_at(df["utc_ns"].to_numpy(), gps_track(path))
        df.insert(0, "run", run)
        df.insert(0, "night", night)
        df.insert(3, "lat", lat)
        df.insert(4, "lon", lon)
        df["measured_class"] = ""
        df["curve_id"] = ""
        if cl is not None:
            rows = cl[(cl["night"] == night) & (cl["run"] == run) & cl["valid"].map(is_true)]
            cam = int(df["camera"].iloc[0]) if len(df) else 2
            a = pd.to_numeric(rows.get(f"frame{cam}_start"), errors="coerce").to_numpy()
            b = pd.to_numeric(rows.get(f"frame{cam}_stop"), errors="coerce").to_numpy()
            fr = df["frame"].to_numpy()
            for i in range(len(rows)):  # one mask per curve
                if np.isfinite(a[i]) and np.isfinite(b[i]):
                    m = (fr >= a[i]) & (fr <= b[i])
                    df.loc[m, "measured_class"] = str(rows["friction_class"].iloc[i])
                    df.loc[m, "curve_id"] = str(rows["curve_id"].iloc[i])
        parts.append(df)
    if not parts:
        raise SpectralError(f"{campaign}: no run with spectral video of the model's cameras.")
    out = pd.concat(parts, ignore_index=True)
    out.insert(0, "utc", pd.to_datetime(out["utc_ns"], utc=True).dt.strftime(
        "%Y-%m-%dT%H:%M:%S.%fZ"))
    return out
