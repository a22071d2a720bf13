"""Writing matplotlib figures: the one tail every picture of the package shares."""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure


def save_figure(fig: Figure, path: str | Path, dpi: int = 130,
                rect: tuple[float, float, float, float] | None = None, layout: bool = True) -> Path:
    """Lay ``fig`` out (``tight_layout``, within ``rect`` if given; ``layout=False`` keeps the
    caller's own spacing), write it to ``path`` (creating its folder) and close it; returns the path."""
    import matplotlib.pyplot as plt  # here, so that importing this module picks no backend

    if layout:
        fig.tight_layout(rect=rect)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path
