"""The real car's lateral grip by speed against a model's: is a trace matched with the grip the car shows?

The real envelope is a high quantile (default the 90th percentile) of |acc_y| per speed band over
the fastest laps of a session; the model's is its steady-state lateral limit at the band's middle
(:func:`racebench.qss_axles.lateral_limit_g`, mintime's tyre and load-transfer model). If a fit
matches a speed trace with a car well below the real envelope, its parameters are absorbing
something else: corners the real lap takes below its limit, or a map or line unlike the real one
(docs/vehicles.md, "Why two apexes stay off").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from racebench.qss_axles import lateral_limit_g
from racebench.vehicle import G_MPS2, Vehicle


@dataclass(frozen=True)
class GripBand:
    """One speed band: the real car's |acc_y| quantile and the model's lateral limit, in g."""

    low_kmh: float
    high_kmh: float
    samples: int
    real_g: float
    model_g: float

    @property
    def model_share(self) -> float:
        """The model's limit as a share of the real car's envelope."""
        return self.model_g / self.real_g


def grip_bands(v_mps: np.ndarray, ay_mps2: np.ndarray, vehicle: Vehicle, *, band_kmh: float = 20.0,
               low_kmh: float = 60.0, high_kmh: float = 260.0, quantile: float = 90.0,
               min_samples: int = 20) -> list[GripBand]:
    """Real |acc_y| quantile per speed band [low, low + band) against ``vehicle``'s limit at its middle.

    Bands with fewer than ``min_samples`` samples are left out; missing samples (NaN) do not count.
    """
    v_kmh = 3.6 * np.asarray(v_mps, float)
    ay_g = np.abs(np.asarray(ay_mps2, float)) / G_MPS2
    if v_kmh.shape != ay_g.shape:
        raise ValueError(f"speed and acc_y differ in length ({v_kmh.size} and {ay_g.size} samples)")
    bands = []
    for lo in np.arange(low_kmh, high_kmh, band_kmh):
        hi = lo + band_kmh
        inside = (v_kmh >= lo) & (v_kmh < hi) & np.isfinite(ay_g)
        if inside.sum() < min_samples:
            continue
        bands.append(GripBand(float(lo), float(hi), int(inside.sum()), float(np.percentile(ay_g[inside], quantile)),
                              float(lateral_limit_g(vehicle, (lo + hi) / 2 / 3.6))))
    return bands


def lap_grip_bands(laps, vehicle: Vehicle, **kwargs) -> list[GripBand]:
    """:func:`grip_bands` over the samples of several laps (objects with ``v_mps`` and ``ay_mps2``)."""
    return grip_bands(np.concatenate([lap.v_mps for lap in laps]), np.concatenate([lap.ay_mps2 for lap in laps]),
                      vehicle, **kwargs)


def grip_warning(bands: list[GripBand], tolerance: float = 0.10, below_kmh: float = 200.0) -> str | None:
    """One sentence if the model is more than ``tolerance`` below the real envelope in any band under
    ``below_kmh`` (above it, real corners are often taken below the limit: energy, traffic); else None."""
    low = [b for b in bands if b.high_kmh <= below_kmh and b.model_share < 1.0 - tolerance]
    if not low:
        return None
    shares = sorted(f"{1.0 - b.model_share:.0%}" for b in low)
    share = shares[0] if shares[0] == shares[-1] else f"{shares[0]}–{shares[-1]}"
    return (f"the car's lateral limit is {share} below the real car's |acc_y| "
            f"envelope at {low[0].low_kmh:.0f}–{low[-1].high_kmh:.0f} km/h: the trace is matched with less grip "
            "than the real car shows (see docs/vehicles.md)")


def envelope_notes(bands: list[GripBand], source: str) -> list[str]:
    """Comment lines for a calibrated TOML: the envelope table and the warning, if any."""
    lines = [f"lateral grip against the real car ({source}): speed band [km/h], samples, real |acc_y| [g], model limit [g]"]
    lines += [f"  {b.low_kmh:.0f}-{b.high_kmh:.0f}: {b.samples}, {b.real_g:.2f}, {b.model_g:.2f}" for b in bands]
    warning = grip_warning(bands)
    return lines + ([f"WARNING: {warning}"] if warning else [])
