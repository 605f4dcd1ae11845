"""How the analysis layer makes and writes a figure: a matplotlib Figure on an Agg canvas, saved as PNG.

No pyplot and no display, so figures are drawn the same on a laptop, a cluster node or in a test, and
nothing is left open between them. Every figure of `desim report`, `desim latency` and `desim radio`
goes through this module, so they share one layout engine and one resolution.
"""

from pathlib import Path

DPI = 110
"""Resolution of every PNG (a 7 x 4.2 in figure is 770 x 462 px)."""


def new_figure(width_in: float, height_in: float):
    """An empty `matplotlib.figure.Figure` of width_in x height_in inches, constrained layout, Agg canvas.

    matplotlib is imported here, not at module level, so commands that draw nothing start fast.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width_in, height_in), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig, path: Path) -> Path:
    """Write `fig` to `path` as PNG at DPI; returns `path`."""
    fig.savefig(path, dpi=DPI)
    return path
