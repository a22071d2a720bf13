"""The shared figure tail: laid out, written (folder created), closed."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt

from aerial_print_env.figures import save_figure


def test_save_figure_writes_a_png_and_closes(tmp_path) -> None:
    fig, ax = plt.subplots()
    ax.plot([0, 1], [1, 0])
    out = save_figure(fig, tmp_path / "new" / "f.png", dpi=50, rect=(0, 0.05, 1, 1))
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not plt.fignum_exists(fig.number)
