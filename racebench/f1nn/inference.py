"""Autoregressive lap prediction: the line d(s) of a whole track from one checkpoint.

1. The track is resampled to the 2.0 m feature grid of the F1 domain (:mod:`features`).
2. The first history window is the centre line (study: d = 0; residual: the mc line, i.e. a
   zero residual). Each step predicts the T offsets after the history, then the windows shift
   forward by T and the prediction becomes history. Future windows depend on geometry only, so
   their encoder runs once, batched, for all steps.
3. To stay fast the lap is split into segments of ~400 m, each predicted by its own chain that
   starts H + T samples early from a centre-line history; all chains run as one batch
   (:func:`autoregress`). Where a chain starts, the previous chain's prediction (made from a
   predicted history) is blended linearly into the new one over (H + T)/2 samples: no jumps, and
   with the last chain running into the first the lap closes. ``chains=1`` is the study's
   single pass around the lap (plus that closing blend).
4. A periodic Gaussian filter (σ = ``smooth_samples``) removes the small steps between
   segments; back in track units the line is interpolated onto the track's grid, the mc line is
   added (residual) and the result is clipped to the corridor for a vehicle ``width_m`` wide.
   Before the mc line is added, the network's line is scaled by the checkpoint's
   ``output_gain`` (1; a gain fitted on the validation tracks was measured and did not help,
   docs/f1nn.md). The direct variant's line is also pulled towards a lower path curvature
   (:func:`path_lowpass`) before it goes back into the corridor.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from racebench.f1nn.checkpoint import Checkpoint
from racebench.f1nn.fast import FastDecoder
from racebench.f1nn.features import (LENGTH_SCALE_M, SAMPLE_STEP_M, LapArrays, Windows, domain_scale,
                                     median_width_m, periodic_gaussian, window_index)
from racebench.f1nn.lapnet import lap_features
from racebench.mincurv import frame_bounds
from racebench.track import Track

CHAIN_SAMPLES = 200
"""Samples per parallel autoregressive chain (400 m in the F1 domain): Spa runs as 17 chains."""
SMOOTH_SAMPLES = 1.5
"""σ of the seam-smoothing Gaussian, in 2.0 m samples of the F1 domain."""
SMOOTH_CUTOFF_M = 40.0
"""Waves of the network's line shorter than this (F1 domain) are damped, as in the expert lines
it learned from (racebench.dataset.smoothing.CUTOFF_M): the autoregression's short wiggles are
noise, and they would dominate the line's curvature and any speed profile on it."""
DIRECT_CORNER_M, DIRECT_PULL = 200.0, 2.0
"""The direct variant's pull towards a lower path curvature (:func:`path_lowpass`, inside the
corridor), chosen on the folds' validation tracks (benchmarks/f1nn_postprocess.py, docs/f1nn.md):
the squared-error network's line is too near the middle of the corridor; the autoregressive
variants keep their plain low-pass (pull 0). Only corner⁴ × pull matters."""
PULL_MIN_CORNERS = 5
"""The pull acts on laps at least this many corner lengths long (F1 domain: 1 km). On a shorter lap
its corner-scale waves are the lap's own lowest harmonics, and it bends the whole line against
the corridor: `builtin:roboracer-l` (a 170 m lap in the F1 domain) QSS 12.07 s with the pull
against 6.92 s without (centre line 6.89 s); on the F1-size builtin tracks (1.4–3.6 km) it changes
the QSS lap by −4.6 … +1.4 % (docs/f1nn.md)."""
CORRIDOR_REACH_M = 40.0
"""Where the line would leave the corridor it is pulled back over this distance each side."""


@dataclass(frozen=True)
class Prediction:
    """The predicted line on the track's grid and how it was made."""

    d_m: np.ndarray
    scale: float
    """Domain scale σ used (1 for F1-size tracks)."""
    n_samples: int
    """Feature-grid samples of the lap."""
    steps: int
    """Autoregressive network evaluations."""


def predict_track(ckpt: Checkpoint, track: Track, width_m: float, d_mc_m: np.ndarray | None = None,
                  smooth_samples: float = SMOOTH_SAMPLES, chains: int | None = None,
                  gain: float | None = None, cutoff_m: float = SMOOTH_CUTOFF_M,
                  corner_m: float = DIRECT_CORNER_M, pull: float | None = None) -> Prediction:
    """The line d(s) [m] on ``track.s_m``; ``d_mc_m`` (on the track grid) for the residual variant.

    ``gain`` scales the network's line (study: d, residual: d − d_mc) after the autoregression;
    default: the checkpoint's ``output_gain``, chosen on its validation tracks (1 if absent).
    ``cutoff_m``: the low-pass cutoff (F1 domain; 0: none); ``corner_m`` and ``pull``: the pull
    towards a lower path curvature of :func:`path_lowpass` (0: none; default: :data:`DIRECT_PULL` for
    the direct variant on a lap of at least :data:`PULL_MIN_CORNERS` corners, 0 otherwise);
    benchmarks/f1nn_postprocess.py.
    """
    if ckpt.variant == "residual" and d_mc_m is None:
        raise ValueError("the residual variant needs the mc line d_mc_m")
    sigma = domain_scale(median_width_m(track.w_left_m, track.w_right_m), tuple(ckpt.meta["width_range_m"]))
    s_f, lap = feature_lap(track, sigma, d_mc_m)
    if ckpt.variant == "direct":  # one pass over the whole lap: no seams to smooth
        line, steps = ckpt.model.lap(lap_features(lap.kappa_radpm, lap.w_left_m, lap.w_right_m,
                                                  ckpt.model.cfg.kappa_smooth)), 1
    else:
        line, steps = autoregress(ckpt.model, lap.geometry(ckpt.variant), ckpt.windows, chains)
        line = periodic_gaussian(line, smooth_samples)
    if pull is None:
        long_lap = lap.n * SAMPLE_STEP_M >= PULL_MIN_CORNERS * corner_m
        pull = DIRECT_PULL if ckpt.variant == "direct" and long_lap else 0.0
    bounds = lap_corridor(lap, width_m * sigma) if pull > 0 else None
    line = path_lowpass(line * LENGTH_SCALE_M, lap.kappa_radpm, SAMPLE_STEP_M, cutoff_m, corner_m, pull,
                        bounds) / LENGTH_SCALE_M
    d = periodic_interp(s_f, line * LENGTH_SCALE_M / sigma, track.length_m, track.s_m)
    d = d * (ckpt.meta.get("output_gain", 1.0) if gain is None else gain)
    if ckpt.variant == "residual":
        d = d + d_mc_m
    return Prediction(into_corridor(track, d, width_m, CORRIDOR_REACH_M / sigma), sigma, lap.n, steps)


def feature_lap(track: Track, sigma: float, d_mc_m: np.ndarray | None = None) -> tuple[np.ndarray, LapArrays]:
    """The feature grid (track metres) and the lap on it in the F1 domain (σ: domain scale):
    κ / σ, border distances (and the mc line) × σ, every 2.0 m of the F1 domain."""
    n = max(int(round(track.length_m * sigma / SAMPLE_STEP_M)), 8)
    s_f = np.arange(n) * (track.length_m / n)
    lap = LapArrays(
        track.name, track.interp(track.kappa_radpm, s_f) / sigma,
        track.interp(track.w_left_m, s_f) * sigma, track.interp(track.w_right_m, s_f) * sigma,
        None if d_mc_m is None else track.interp(d_mc_m, s_f) * sigma)
    return s_f, lap


@torch.inference_mode()
def autoregress(model, geo: np.ndarray, w: Windows, chains: int | None = None) -> tuple[np.ndarray, int]:
    """Scaled line (N,) for scaled geometry (N, C_g); returns it and the sequential steps.

    The lap is cut into ``chains`` segments (default: one per :data:`CHAIN_SAMPLES`); each chain
    starts W = H + T samples before its segment from a zero-line history and runs forward by T
    per step, all chains as one batch. Over the last W/2 samples before a segment the previous
    chain's (mature) prediction is blended linearly into the new chain's. With one chain this
    is the study's procedure plus the closing blend at the start/finish line.
    """
    n = len(geo)
    warm = w.history + w.target
    k = chains or max(1, n // CHAIN_SAMPLES)
    k = max(1, min(k, n // warm))
    a = np.round(np.arange(k + 1) * n / k).astype(int)
    seg = np.diff(a)
    steps = -(-(int(seg.max()) + warm) // w.target)
    starts = (a[:-1][None, :] - warm + np.arange(steps)[:, None] * w.target) % n  # (steps, K)
    ih, jf = window_index(starts.ravel(), n, w)
    g = torch.from_numpy(np.ascontiguousarray(geo, dtype=np.float32))
    fast = _fast_decoder(model)
    fut_enc = fast.encode_future(model, g[torch.from_numpy(jf)]).reshape(steps, k, w.future, -1)
    hist_geo = g[torch.from_numpy(ih)].reshape(steps, k, w.history, -1)
    buf = torch.zeros(k, w.history + steps * w.target)
    hist = torch.empty(k, w.history, geo.shape[1] + 1)
    for j in range(steps):
        o = j * w.target
        hist[:, :, :-1] = hist_geo[j]
        hist[:, :, -1] = buf[:, o: o + w.history]
        buf[:, w.history + o: w.history + o + w.target] = fast(hist, fut_enc[j])
    pred = buf[:, w.history:].numpy()  # pred[c, i]: sample a_c − warm + i
    line = np.empty(n)
    for c in range(k):
        line[a[c]: a[c + 1]] = pred[c, warm: warm + seg[c]]
    half = min(warm // 2, n)
    ramp = np.arange(1, half + 1) / half  # weight of the new chain
    for c in range(k):
        q = (a[c] - half + np.arange(half)) % n
        line[q] = ramp * pred[c, warm - half: warm] + (1 - ramp) * line[q]
    return line, steps


def _fast_decoder(model) -> FastDecoder:
    """One :class:`FastDecoder` per (eval-mode, unchanging) model, kept on the model."""
    fast = getattr(model, "_fast_decoder", None)
    if fast is None:
        fast = FastDecoder(model)
        object.__setattr__(model, "_fast_decoder", fast)
    return fast


def periodic_lowpass(values: np.ndarray, step_m: float, cutoff_m: float) -> np.ndarray:
    """The periodic smoothing spline of ``values`` (FFT): min Σ(x − v)² + λ Σ(D₂x)², λ = (cutoff/2π)⁴,
    which halves a wave of length ``cutoff_m`` and keeps longer ones (racebench.dataset.smoothing
    without bounds)."""
    omega = 2 * np.pi * np.fft.rfftfreq(len(values), d=step_m) * step_m
    d2 = (2 - 2 * np.cos(omega)) / step_m**2
    lam = (cutoff_m / (2 * np.pi)) ** 4
    return np.fft.irfft(np.fft.rfft(values) / (1 + lam * d2**2), n=len(values))


def path_lowpass(d_m: np.ndarray, kappa_ref_radpm: np.ndarray, step_m: float, cutoff_m: float, corner_m: float,
                 pull: float, bounds: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """``d_m`` smoothed as :func:`periodic_lowpass` and pulled towards a lower path curvature (FFT;
    a QP where ``bounds`` bind).

    The path's curvature is κ_ref + d'' to first order (left positive). The result minimizes
    Σ(x − d)² + λ_s Σ(D₂x)² + ``pull`` · λ_c Σ(D₂x + κ_ref)², λ = (length/2π)⁴ for ``cutoff_m``
    (λ_s) and ``corner_m`` (λ_c): the last term straightens the path the way the min-curvature
    line does, most at waves of about ``corner_m`` (a corner's length). ``bounds`` = (lower,
    upper) [m]: the same minimum subject to lower ≤ x ≤ upper, a banded QP (:func:`bounded_fit`)
    solved only where the unbounded answer leaves them; without bounds the corridor pull-back comes
    after, and its bumps cost the lap what the pull gained. ``pull`` = 0 is :func:`periodic_lowpass`.
    A squared-error network puts its line too near the middle where it is unsure; this moves it
    towards wide entries and apexes without the mc line's optimization (docs/f1nn.md).
    """
    omega = 2 * np.pi * np.fft.rfftfreq(len(d_m), d=step_m) * step_m
    d2 = -(2 - 2 * np.cos(omega)) / step_m**2  # symbol of the periodic second difference
    lam_s, lam_c = (cutoff_m / (2 * np.pi)) ** 4, pull * (corner_m / (2 * np.pi)) ** 4
    num = np.fft.rfft(d_m) - lam_c * d2 * np.fft.rfft(kappa_ref_radpm)
    x = np.fft.irfft(num / (1 + (lam_s + lam_c) * d2**2), n=len(d_m))
    if bounds is None or np.all((x >= bounds[0]) & (x <= bounds[1])):
        return x
    fit = bounded_fit(d_m, kappa_ref_radpm, step_m, lam_s + lam_c, lam_c, *bounds)
    return np.clip(x, *bounds) if fit is None else fit


def bounded_fit(d_m: np.ndarray, kappa_ref_radpm: np.ndarray, step_m: float, lam: float, lam_c: float,
                lower_m: np.ndarray, upper_m: np.ndarray) -> np.ndarray | None:
    """argmin ½Σ(x − d)² + ½λ Σ(D₂x)² + λ_c Σ κ_ref·D₂x subject to lower ≤ x ≤ upper (PIQP; D₂ the
    periodic second difference over step²): :func:`path_lowpass`'s problem with the corridor as
    bounds (λ = λ_s + λ_c). Its Hessian I + λ D₂ᵀD₂ is pentadiagonal apart from the periodic
    corners, so an interior-point iteration costs O(N). None where PIQP does not converge (the
    caller then clips the unbounded answer)."""
    import piqp
    import scipy.sparse as sp

    from racebench.dataset.smoothing import periodic_second_difference

    n = len(d_m)
    d2 = periodic_second_difference(n, step_m)
    hessian = sp.triu(sp.identity(n, format="csc") + lam * (d2.T @ d2), format="csc")
    solver = piqp.SparseSolver()
    solver.setup(hessian, lam_c * (d2.T @ kappa_ref_radpm) - d_m, x_l=lower_m, x_u=upper_m)
    if solver.solve() != piqp.PIQP_SOLVED:
        return None
    return np.clip(np.asarray(solver.result.x), lower_m, upper_m)


def lap_corridor(lap: LapArrays, width_m: float) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) of d [m] on the lap's grid for a vehicle ``width_m`` wide (both in the lap's
    units); where the corridor is narrower than the vehicle, both are its middle."""
    lower, upper = -lap.w_right_m + width_m / 2, lap.w_left_m - width_m / 2
    narrow = lower > upper
    mid = 0.5 * (lower + upper)
    return np.where(narrow, mid, lower), np.where(narrow, mid, upper)


def into_corridor(track: Track, d_m: np.ndarray, width_m: float, reach_m: float, rounds: int = 3) -> np.ndarray:
    """``d_m`` moved into the corridor without kinks: each point beyond a limit is pulled back by
    a raised-cosine bump ``reach_m`` wide on either side (the largest bump where they overlap),
    so the line bends away from the border over a stretch instead of being notched by a clip."""
    d = np.asarray(d_m, float)
    half = max(int(round(reach_m / track.step_m)), 1)
    offsets = np.arange(-half, half + 1)
    bump = 0.5 * (1 + np.cos(np.pi * offsets / (half + 1)))
    for _ in range(rounds):
        push = clip_to_corridor(track, d, width_m) - d
        if not np.any(push):
            break
        up, down = np.zeros_like(d), np.zeros_like(d)
        for k, b in zip(offsets, bump):
            shifted = np.roll(push, k) * b
            up, down = np.maximum(up, shifted), np.minimum(down, shifted)
        d = d + up + down
    return clip_to_corridor(track, d, width_m)


def periodic_interp(s_src: np.ndarray, v_src: np.ndarray, length: float, s_dst: np.ndarray) -> np.ndarray:
    """Linear interpolation of a periodic signal given on ``s_src`` ⊂ [0, length)."""
    return np.interp(np.mod(s_dst, length), np.append(s_src, length), np.append(v_src, v_src[0]))


def clip_to_corridor(track: Track, d_m: np.ndarray, width_m: float, min_spacing_ratio: float = 0.5) -> np.ndarray:
    """d kept width/2 inside both borders (and off the reference line's centres of curvature,
    as for the mc line); where the corridor is narrower than the vehicle, its middle."""
    lb, ub = -track.w_right_m + width_m / 2, track.w_left_m - width_m / 2
    try:
        lb, ub = frame_bounds(track, lb, ub, min_spacing_ratio)
    except ValueError:  # InputError: no room left somewhere; the plain bounds then
        pass
    mid = 0.5 * (lb + ub)
    return np.where(lb > ub, mid, np.clip(d_m, lb, np.maximum(lb, ub)))
