"""A solver's own state at the end of a run, stored beside its line so a later run can restart from it.

A :class:`StoredSolution` is named arrays (``mintime``: the NLP's primal vector ``w``, the bound
and constraint multipliers ``lam_x`` and ``lam_g``, the grid ``s_m`` and the variable scales) and
a small JSON header ``meta`` (the solver, the grid step, the vehicle's parameter hash and
parameters, the settings that shape the NLP). The solver that wrote it is the one that reads it
(:mod:`racebench.mintime.warm`); the harness only stores and finds it
(``lines/<key>.solution.npz``, docs/results.md).

One ``.npz`` file (compressed, float64): the arrays under their names and ``meta`` as a JSON text.
"""

from __future__ import annotations

import io
import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from racebench.errors import InputError

META_KEY = "__meta__"


def vehicle_params(vehicle) -> dict[str, float]:
    """A vehicle's numeric parameters as flat ``field → value`` (tyres as ``tyre_front.B``)."""
    out = {}
    for key, value in asdict(vehicle).items():
        if isinstance(value, dict):
            out.update({f"{key}.{k}": float(v) for k, v in value.items()})
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            out[key] = float(value)
    return out


def parameter_distance(a: dict[str, float], b: dict[str, float]) -> float:
    """How far apart two cars' parameters are: the sum of relative differences over the fields
    both have (0 for the same car); a field only one of them has counts 1."""
    keys = set(a) | set(b)
    return float(sum(abs(a[k] - b[k]) / max(abs(a[k]), abs(b[k]), 1e-12) if k in a and k in b else 1.0
                     for k in keys))


@dataclass
class StoredSolution:
    """Named arrays and a JSON header; ``source_key`` is the run key it was read from ('' when new)."""

    arrays: dict[str, np.ndarray]
    meta: dict[str, Any] = field(default_factory=dict)
    source_key: str = ""

    @property
    def solver(self) -> str:
        return str(self.meta.get("solver", ""))

    def to_bytes(self) -> bytes:
        """The compressed ``.npz`` file's bytes (written atomically by the results store)."""
        buf = io.BytesIO()
        payload = {k: np.asarray(v) for k, v in self.arrays.items()}
        np.savez_compressed(buf, **payload, **{META_KEY: np.array(json.dumps(self.meta, default=float))})
        return buf.getvalue()

    @classmethod
    def from_bytes(cls, data: bytes, where: str = "solution", source_key: str = "") -> "StoredSolution":
        """Read back :meth:`to_bytes`; anything else is one error naming ``where``."""
        try:
            with np.load(io.BytesIO(data), allow_pickle=False) as npz:
                arrays = {k: npz[k] for k in npz.files if k != META_KEY}
                meta = json.loads(str(npz[META_KEY])) if META_KEY in npz.files else None
        except (OSError, ValueError, KeyError, EOFError) as exc:
            raise InputError(f"{where}: not a stored solution ({type(exc).__name__}: {exc})") from None
        if not isinstance(meta, dict):
            raise InputError(f"{where}: not a stored solution (no JSON header '{META_KEY}')")
        return cls(arrays=arrays, meta=meta, source_key=source_key)

    @classmethod
    def load(cls, path: Path | str, source_key: str = "") -> "StoredSolution":
        path = Path(path)
        try:
            data = path.read_bytes()
        except OSError as exc:
            raise InputError(f"{path}: cannot be read ({exc.strerror or exc})") from None
        return cls.from_bytes(data, where=str(path), source_key=source_key)
