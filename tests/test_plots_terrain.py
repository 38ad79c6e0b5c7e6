"""The trajectory figure on ground other than a plane: a hillshaded top view with friction
patches outlined under the path, and the side profile of z, roll and pitch."""

import dataclasses

import matplotlib
import numpy as np
import pytest

import skidsteer as ss
from skidsteer.physics.terrain import Bumps, FrictionMap, Heightmap, Plane
from skidsteer.views import plots

matplotlib.use("Agg")

ICE = FrictionMap(np.where(np.arange(30)[None, :] >= 10, 0.1, 0.8) + np.zeros((20, 1)), 0.1,
                  (-0.5, -1.0))


@pytest.fixture(scope="module")
def run():
    """A 1 s straight run, re-labelled as on a bumpy ground with an ice patch (the figure draws
    what the trajectory carries; which model made it does not matter here), with contact
    heights contact_z1..4 as a 3-D model would report them."""
    tr = ss.simulate(ss.pioneer3at(), "straight", duration=1.0)
    ground = Bumps.sine(0.02, 0.8, friction_map=ICE)
    pose = tr.pose.copy()
    pose[:, 2] = ground.height(pose[:, 0], pose[:, 1]) + 0.2
    outputs = dict(tr.outputs, **{f"contact_z{i}": pose[:, 2] - 0.1 * i for i in range(1, 5)})
    return dataclasses.replace(tr, terrain=ground, pose=pose, outputs=outputs)


def test_summary_on_3d_ground_has_the_terrain_and_profile_panels(run, tmp_path):
    fig = plots.summary(run, tmp_path / "s.png")
    labels = [ax.get_xlabel() for ax in fig.axes]
    assert "world x (m)" in labels and "distance along the CG path (m)" in labels
    assert (tmp_path / "s.png").stat().st_size > 10_000
    flat = plots.summary(ss.simulate(ss.pioneer3at(), "straight", duration=0.3))
    assert len(flat.axes) == 4  # a plane keeps the four-panel figure


def test_profile_draws_the_ground_under_the_cg_and_each_contact(run):
    z_ax, angle_ax = plots.terrain_profile(run)
    lines = {ln.get_label(): ln for ln in z_ax.get_lines()}
    ground = lines["ground under the CG"].get_ydata()
    np.testing.assert_allclose(ground, run.terrain.height(run.pose[:, 0], run.pose[:, 1]))
    for i in range(1, 5):
        assert any(k.startswith(f"contact_z{i} ") for k in lines)
    s = lines["ground under the CG"].get_xdata()
    assert s[-1] == pytest.approx(run.path_length(), rel=1e-9)
    pitch = {ln.get_label(): ln for ln in angle_ax.get_lines()}["pitch"].get_ydata()
    np.testing.assert_allclose(pitch, np.degrees(run.pose[:, 4]))


def test_top_view_outlines_the_ice_patch_at_its_cell_edge(run):
    """The µ grid switches between columns 9 and 10: the cell edge at x = -0.5 + 9.5·0.1 =
    0.45 m; and the map's own left edge, x = -0.55 m, is a µ change too (0.8 on the map, the
    vehicle's µ off it). The contours lie there, within one shading cell."""
    ax = plots.terrain_top_view(run)
    contours = [c for c in ax.collections if hasattr(c, "get_paths") and c.get_paths()]
    xs = np.concatenate([p.vertices[:, 0] for c in contours for p in c.get_paths()
                         if len(p.vertices)])
    x0, x1, _, _ = plots.terrain_extent(run)
    cell = (x1 - x0) / (plots.TERRAIN_GRID - 1)
    near = np.minimum(np.abs(xs - 0.45), np.abs(xs + 0.55))
    assert np.all(near <= cell)
    assert np.any(np.abs(xs - 0.45) <= cell) and np.any(np.abs(xs + 0.55) <= cell)
    assert ax.get_images()  # the hillshade


def test_top_view_of_a_heightmap_spans_its_map():
    hm = Heightmap(np.zeros((5, 7)), 0.5, (-1.0, -1.0))
    tr = dataclasses.replace(ss.simulate(ss.pioneer3at(), "straight", duration=0.2), terrain=hm)
    assert plots.terrain_extent(tr) == (-1.0, 2.0, -1.0, 1.0)
    assert plots.on_plane(tr) is False and plots.on_plane(
        dataclasses.replace(tr, terrain=Plane())) is True
