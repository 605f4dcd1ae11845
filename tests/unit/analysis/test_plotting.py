"""The one figure helper: size in inches at DPI, an Agg canvas of its own, no pyplot figure left open."""

import struct

from analysis.plotting import DPI, new_figure, save_figure


def png_size(path) -> tuple[int, int]:
    """Width and height in pixels from a PNG's IHDR chunk."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def test_a_figure_is_saved_at_its_size_times_the_dpi(tmp_path):
    fig = new_figure(7.0, 4.2)
    fig.add_subplot().plot([0, 1], [1, 0])
    path = save_figure(fig, tmp_path / "f.png")
    assert path == tmp_path / "f.png"
    assert png_size(path) == (round(7.0 * DPI), round(4.2 * DPI)) == (770, 462)
    assert fig.get_layout_engine().__class__.__name__ == "ConstrainedLayoutEngine"


def test_figures_do_not_go_through_pyplot():
    from matplotlib._pylab_helpers import Gcf

    fig = new_figure(2.0, 2.0)
    assert type(fig.canvas).__name__ == "FigureCanvasAgg"
    assert all(manager.canvas.figure is not fig for manager in Gcf.get_all_fig_managers())
