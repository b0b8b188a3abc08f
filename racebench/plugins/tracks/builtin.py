"""Tracks that racebench generates itself, so ``bench run`` works on a machine with no data.

Most are laid out as a sequence of straights and constant-radius arcs ("turtle" segments),
closed exactly by spreading the small closure error along the lap, then smoothed like any other
track; ``figure-eight`` is a lemniscate of Gerono whose two passes cross on a bridge (a
grade-separated crossover, like Suzuka's). All are deterministic.
"""

from __future__ import annotations

import numpy as np

from racebench import hookimpl
from racebench.errors import InputError
from racebench.track import Track

# segment: ("S", length_m) straight, ("L"|"R", radius_m, angle_deg) arc to the left / right.
LAYOUTS: dict[str, dict] = {
    "roboracer-l": {
        "description": "1:10 RoboRacer test track shaped like an L: straights, five left corners, one right",
        "vehicle": "roboracer", "half_width_m": 0.9,
        "segments": [("S", 7.0), ("L", 1.5, 90), ("S", 1.5), ("L", 1.5, 90), ("S", 3.5),
                     ("R", 1.5, 90), ("S", 1.5), ("L", 1.5, 90), ("S", 0.5), ("L", 1.5, 90),
                     ("S", 6.0), ("L", 1.5, 90)],
    },
    "hairpin": {
        "description": "full-size circuit with two hairpins joined by long straights and a kink",
        "vehicle": "f1", "half_width_m": 6.0,
        "segments": [("S", 900.0), ("L", 20.0, 180), ("S", 300.0), ("R", 100.0, 30), ("L", 100.0, 30),
                     ("S", 600.0), ("L", 33.397, 180), ("S", 100.0)],
    },
    "chicane": {
        "description": "full-size circuit: long straights broken by two chicanes, four 90° corners",
        "vehicle": "f1", "half_width_m": 6.0,
        "segments": [("S", 300.0), ("R", 25.0, 45), ("L", 25.0, 90), ("R", 25.0, 45), ("S", 400.0),
                     ("L", 40.0, 90), ("S", 300.0), ("L", 40.0, 90), ("S", 200.0), ("L", 30.0, 45),
                     ("R", 30.0, 90), ("L", 30.0, 45), ("S", 485.86), ("L", 40.0, 90), ("S", 300.0),
                     ("L", 40.0, 90)],
    },
    "sweepers": {
        "description": "full-size circuit of fast sweepers (R 150–400 m) and one slow corner",
        "vehicle": "f1", "half_width_m": 6.0,
        "segments": [("S", 400.0), ("L", 300.0, 60), ("R", 200.0, 40), ("L", 150.0, 100),
                     ("S", 250.0), ("L", 400.0, 40), ("R", 250.0, 30), ("L", 180.0, 80),
                     ("S", 738.25), ("L", 30.0, 90), ("S", 578.02), ("L", 100.0, 60), ("S", 100.0)],
    },
}


CURVES: dict[str, dict] = {
    "figure-eight": {
        "description": "figure-eight (lemniscate of Gerono, 600 m × 150 m): the passes cross on a "
                       "bridge at 53°; corners R 75 m",
        "vehicle": "f1", "half_width_m": 6.0, "half_length_m": 300.0, "half_height_m": 75.0,
    },
}


def gerono(half_length_m: float, half_height_m: float, step_m: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """Points of x = a·sin φ, y = b·sin 2φ (last point not repeated), about ``step_m`` apart.

    It crosses itself at the origin (φ = 0 and π) at 2·atan(2b/a); the tightest radius is
    4b²/a at the lobes' ends. Starts at φ = π/4 (on the way to the first lobe, so s = 0 is not
    at the crossing), sampled so that no point lies on the crossing.
    """
    a, b = half_length_m, half_height_m
    n = int(np.ceil(4.4 * a / step_m))
    phi = np.pi / 4 + (np.arange(n) + 0.5) * (2 * np.pi / n)
    return a * np.sin(phi), b * np.sin(2 * phi)


def turtle(segments, step_m: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """Points along straights and arcs (last point not repeated), closed exactly."""
    x, y, th = 0.0, 0.0, 0.0
    xs, ys = [], []
    for seg in segments:
        if seg[0] == "S":
            n = max(int(np.ceil(seg[1] / step_m)), 1)
            t = np.arange(n) * (seg[1] / n)
            xs.append(x + t * np.cos(th))
            ys.append(y + t * np.sin(th))
            x, y = x + seg[1] * np.cos(th), y + seg[1] * np.sin(th)
        else:
            side = 1.0 if seg[0] == "L" else -1.0
            r, ang = seg[1], np.radians(seg[2])
            n = max(int(np.ceil(r * ang / step_m)), 2)
            phi = np.arange(n) * (ang / n)
            cx, cy = x - side * r * np.sin(th), y + side * r * np.cos(th)
            a = th + side * phi
            xs.append(cx + side * r * np.sin(a))
            ys.append(cy - side * r * np.cos(a))
            th += side * ang
            x, y = cx + side * r * np.sin(th), cy - side * r * np.cos(th)
    px, py = np.concatenate(xs), np.concatenate(ys)
    frac = np.arange(len(px)) / len(px)
    return px - frac * x, py - frac * y


class BuiltinTracks:
    namespace = "builtin"

    def names(self) -> list[str]:
        return list(LAYOUTS) + list(CURVES)

    def describe(self, name: str) -> str:
        lay = LAYOUTS[name] if name in LAYOUTS else CURVES[name]
        return f"{lay['description']} (vehicle: {lay['vehicle']})"

    def load(self, name: str, step_m: float) -> Track:
        if name in CURVES:
            cur = CURVES[name]
            x, y = gerono(cur["half_length_m"], cur["half_height_m"])
            w = np.full(len(x), cur["half_width_m"])
            track = Track.from_points(x, y, w, w, name=f"builtin:{name}", step_m=step_m, smoothing_m=20.0,
                                      vehicle=cur["vehicle"], source=f"racebench builtin curve '{name}'")
            track.meta["description"] = cur["description"]
            return track
        if name not in LAYOUTS:
            raise InputError(f"unknown builtin track '{name}' (known: {', '.join(self.names())})")
        lay = LAYOUTS[name]
        scale = 0.05 if lay["vehicle"] == "roboracer" else 0.5
        x, y = turtle(lay["segments"], step_m=scale)
        w = np.full(len(x), lay["half_width_m"])
        # A RoboRacer track at the F1 default step of 2 m would have ~15 points: use 0.1 m there
        # unless the caller asks for something finer.
        step = min(step_m, 0.1) if lay["vehicle"] == "roboracer" else step_m
        track = Track.from_points(x, y, w, w, name=f"builtin:{name}", step_m=step, smoothing_m=2.0 if lay['vehicle'] == 'roboracer' else 20.0,
                                  vehicle=lay["vehicle"], source=f"racebench builtin layout '{name}'")
        track.meta["description"] = lay["description"]
        return track


@hookimpl
def racebench_track_providers():
    return [BuiltinTracks()]
