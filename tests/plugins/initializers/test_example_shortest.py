"""The example plugin's shortest-path seed: curvature from the geometry, not from border kinks."""

import numpy as np

from racebench.harness.plugins import load_registry
from racebench.options import resolve
from racebench.tumdb import load_track


def test_shortest_path_has_no_kinks_and_stays_nearly_shortest(shared_data):
    reg = load_registry()
    init, f1 = reg.initializers["shortest"], reg.vehicles["f1"]
    track = load_track("IMS", 2.0)
    smooth = init.generate(track, f1, resolve(init))
    pure = init.generate(track, f1, resolve(init, {"smooth_m2": "0"}))

    def length(line):
        return np.hypot(*np.diff(np.vstack([line.xy, line.xy[:1]]), axis=0).T).sum()

    # the pure polygon inherits the kinks of the sampled border widths (|κ| 0.04 1/m on IMS)
    assert np.abs(pure.kappa_radpm).max() > 0.03
    assert np.abs(smooth.kappa_radpm).max() < 0.5 * np.abs(pure.kappa_radpm).max()
    assert length(smooth) < length(pure) * 1.0001
