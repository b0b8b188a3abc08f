"""A predictive pure-pursuit controller that follows a line and its speed profile.

Each control period it

1. predicts the car's pose ``predict_s`` ahead (constant speed and yaw rate: the actuator and
   loop delay it has to make up for),
2. projects the predicted position onto the line (arc length s, lateral error),
3. takes the look-ahead point at s + L_d along the line, L_d = clip(ld_min_m + ld_gain_s·v,
   ld_min_m, ld_max_m) (look-ahead grows with speed), and steers with the pure-pursuit law
   δ = atan(2·L·sin α / ℓ) (α: bearing of the point from the heading, ℓ: its distance),
4. commands the force for the line's speed at the predicted point: Fx = m·(a_line + k_v·e_v +
   k_i·∫e_v dt) plus drag and rolling resistance, e_v = v_line·speed_scale − v, the integral term
   clamped (anti-windup).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from racebench.bridge.message import LineMessage
from racebench.errors import InputError
from racebench.vehicle import G_MPS2, Vehicle


@dataclass(frozen=True)
class ControllerConfig:
    ld_min_m: float = 0.4
    ld_gain_s: float = 0.1
    ld_max_m: float = 2.0
    predict_s: float = 0.1
    speed_gain_1ps: float = 4.0
    speed_integral_gain_1ps2: float = 4.0
    """Integral action on the speed error (makes up for cornering drag the feed-forward misses)."""
    speed_integral_max_mps2: float = 1.0
    """Anti-windup: the integral term's share of the acceleration command is clamped to this."""
    speed_scale: float = 1.0
    """Multiplies the line's speed profile (1.0: drive the planned speeds)."""
    period_s: float = 0.02
    """Control period (50 Hz)."""

    def __post_init__(self):
        for name in ("ld_min_m", "ld_max_m", "speed_scale", "period_s"):
            if not getattr(self, name) > 0:
                raise InputError(f"{name} must be > 0 (got {getattr(self, name)})")
        for name in ("ld_gain_s", "predict_s", "speed_gain_1ps", "speed_integral_gain_1ps2", "speed_integral_max_mps2"):
            if getattr(self, name) < 0:
                raise InputError(f"{name} must be ≥ 0 (got {getattr(self, name)})")
        if self.ld_max_m < self.ld_min_m:
            raise InputError(f"ld_max_m must be ≥ ld_min_m (got {self.ld_max_m} < {self.ld_min_m})")


class LineGeometry:
    """A closed line for projections: points, arc length, speeds, border room."""

    def __init__(self, msg: LineMessage):
        c = msg.columns
        self.message = msg
        self.x, self.y = c["x_m"], c["y_m"]
        seg = np.hypot(np.roll(self.x, -1) - self.x, np.roll(self.y, -1) - self.y)
        self.s = np.concatenate([[0.0], np.cumsum(seg[:-1])])
        self.length_m = float(seg.sum())
        self.n = len(self.x)
        self.v, self.a = c["vx_mps"], c["ax_mps2"]
        self.d_left, self.d_right = c["d_left_m"], c["d_right_m"]
        self._s_ext = np.append(self.s, self.length_m)
        self._window = max(int(np.ceil(3.0 / max(self.length_m / self.n, 1e-3))), 8)

    def interp(self, values: np.ndarray, s_m) -> np.ndarray | float:
        return np.interp(np.mod(s_m, self.length_m), self._s_ext, np.append(values, values[0]))

    def point(self, s_m: float) -> tuple[float, float]:
        return float(self.interp(self.x, s_m)), float(self.interp(self.y, s_m))

    def project(self, x_m: float, y_m: float, i_guess: int | None = None) -> tuple[int, float, float]:
        """(nearest index, arc length s [m], signed lateral error [m], left positive)."""
        if i_guess is None:
            i = int(np.argmin((self.x - x_m) ** 2 + (self.y - y_m) ** 2))
        else:
            idx = np.arange(i_guess - self._window, i_guess + self._window + 1) % self.n
            i = int(idx[np.argmin((self.x[idx] - x_m) ** 2 + (self.y[idx] - y_m) ** 2)])
        best = None
        for a in ((i - 1) % self.n, i):
            b = (a + 1) % self.n
            ex, ey = self.x[b] - self.x[a], self.y[b] - self.y[a]
            l2 = ex * ex + ey * ey
            t = min(max(((x_m - self.x[a]) * ex + (y_m - self.y[a]) * ey) / l2, 0.0), 1.0)
            px, py = self.x[a] + t * ex, self.y[a] + t * ey
            dist2 = (x_m - px) ** 2 + (y_m - py) ** 2
            if best is None or dist2 < best[0]:
                side = math.copysign(1.0, ex * (y_m - self.y[a]) - ey * (x_m - self.x[a]))
                seg_len = self.length_m - self.s[a] if b == 0 else self.s[b] - self.s[a]
                best = (dist2, float((self.s[a] + t * seg_len) % self.length_m), side * math.sqrt(dist2))
        return i, best[1], best[2]


class PurePursuit:
    """Steering and force commands for one car on one line."""

    def __init__(self, line: LineGeometry, vehicle: Vehicle, config: ControllerConfig | None = None):
        self.line = line
        self.vehicle = vehicle
        self.config = config or ControllerConfig()
        self._i: int | None = None
        self._a_int = 0.0

    def lookahead_m(self, v_mps: float) -> float:
        c = self.config
        return min(max(c.ld_min_m + c.ld_gain_s * v_mps, c.ld_min_m), c.ld_max_m)

    def command(self, state: list[float]) -> tuple[float, float]:
        """(δ_cmd [rad], Fx_cmd [N]) for the state (see :mod:`racebench.bridge.model`)."""
        c, veh, line = self.config, self.vehicle, self.line
        x, y, psi, vx, vy, r = state[:6]
        t = c.predict_s
        psi_p = psi + r * t
        mid = psi + 0.5 * r * t
        xp = x + t * (vx * math.cos(mid) - vy * math.sin(mid))
        yp = y + t * (vx * math.sin(mid) + vy * math.cos(mid))
        self._i, s, _e = line.project(xp, yp, self._i)
        ld = self.lookahead_m(vx)
        tx, ty = line.point(s + ld)
        dx, dy = tx - xp, ty - yp
        alpha = math.atan2(dy, dx) - psi_p
        dist = max(math.hypot(dx, dy), 1e-3)
        delta = math.atan2(2.0 * veh.wheelbase_m * math.sin(alpha), dist)
        v_ref = float(line.interp(line.v, s)) * c.speed_scale
        a_ref = float(line.interp(line.a, s)) * c.speed_scale ** 2
        resist = veh.drag_coeff_kgpm * vx * vx + veh.rolling_resistance * veh.mass_kg * G_MPS2
        err = v_ref - vx
        if c.speed_integral_gain_1ps2 > 0:
            lim = c.speed_integral_max_mps2
            self._a_int = min(max(self._a_int + c.speed_integral_gain_1ps2 * err * c.period_s, -lim), lim)
        fx = veh.mass_kg * (a_ref + c.speed_gain_1ps * err + self._a_int) + resist
        return delta, fx
