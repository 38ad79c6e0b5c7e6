import matplotlib
import pytest

import skidsteer as ss
from skidsteer import plots

matplotlib.use("Agg")


@pytest.fixture(scope="module")
def curve():
    return ss.simulate(ss.pioneer3at(), "curve", duration=2.0)


def test_top_view_draws_an_outline_and_four_wheels_per_interval(curve):
    ax = plots.top_view(curve, every=0.5, show_circle=False)
    # 0, 0.5, 1, 1.5, 2 s: five outlines, each a body and four wheels
    assert len(ax.patches) == 5 * 5
    labels = [line.get_label() for line in ax.get_lines()]
    assert "coulomb: CG" in labels and any("marker" in lab for lab in labels)


def test_summary_figure_is_written_atomically(tmp_path, curve):
    out = tmp_path / "s.png"
    curve.plot(out)
    assert out.read_bytes()[:4] == b"\x89PNG"
    assert [p.name for p in tmp_path.iterdir()] == ["s.png"]


def test_wheel_load_plot_has_the_four_wheels(curve):
    ax = plots.wheel_loads(curve)
    assert [line.get_label() for line in ax.get_lines()] == ["N1 FL", "N2 FR", "N3 RL", "N4 RR"]
