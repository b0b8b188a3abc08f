"""save_figure: one PNG at the asked resolution, its folder made, the figure closed."""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from racebench.figures import save_figure  # noqa: E402


def test_a_figure_is_written_at_its_dpi_and_closed(tmp_path):
    fig, ax = plt.subplots(figsize=(4, 3))
    ax.plot([0, 1], [0, 1])
    path = save_figure(fig, tmp_path / "new" / "folder" / "line.png", dpi=50)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = plt.imread(path).shape[1::-1]
    assert (width, height) == (200, 150)
    assert fig.number not in plt.get_fignums()
