"""The [terrain] table: every type loads from TOML with its files relative to the TOML file,
and every bad input is one ParameterError naming the key, its value and what is allowed."""

import math
import subprocess
import sys

import numpy as np
import pytest

import skidsteer as ss
from skidsteer.physics.terrain import Bumps, Heightmap, Plane, Ramp, Step, load_terrain


def write(tmp_path, text, name="terrain.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.fixture
def ground(tmp_path):
    """A 4 x 5 (rows x columns) heightmap as .npy and .csv, rising 0.1 m per column."""
    z = np.tile(0.1 * np.arange(5.0), (4, 1)) + 0.01 * np.arange(4.0)[:, None]
    np.save(tmp_path / "ground.npy", z)
    np.savetxt(tmp_path / "ground.csv", z, delimiter=",")
    return z


@pytest.mark.parametrize("name", ["ground.npy", "ground.csv"])
def test_heightmap_from_npy_or_csv_relative_to_the_file(tmp_path, ground, name):
    sub = tmp_path / "scen"
    sub.mkdir()
    p = write(sub, f'[terrain]\nheightmap = "../{name}"\ncell_size = 0.5\n'
              'origin = [1.0, -1.0]\n')
    hm = load_terrain(p)
    assert isinstance(hm, Heightmap) and hm.extent == (1.0, 3.0, -1.0, 0.5)
    np.testing.assert_allclose(hm.z, ground)
    # node [j, i] is at (origin + i·cell, origin + j·cell): rows along y, columns along x
    assert hm.height(1.0 + 3 * 0.5, -1.0 + 2 * 0.5) == pytest.approx(ground[2, 3])


def test_image_needs_a_height_scale_and_is_read_as_a_top_view(tmp_path):
    from PIL import Image
    img = np.zeros((3, 4), dtype=np.uint8)
    img[0, :] = 255  # the top row of the picture: the highest y
    Image.fromarray(img).save(tmp_path / "g.png")
    with pytest.raises(ss.ParameterError, match="terrain.height_scale: missing"):
        load_terrain(write(tmp_path, '[terrain]\nheightmap = "g.png"\ncell_size = 1.0\n'))
    hm = load_terrain(write(tmp_path, '[terrain]\nheightmap = "g.png"\ncell_size = 1.0\n'
                            "height_scale = 0.2\n"))
    np.testing.assert_allclose(hm.z[:, 0], [0.0, 0.0, 0.2])  # row 2 = y 2 m = the top


def test_friction_classes_and_grids(tmp_path, ground):
    np.savetxt(tmp_path / "cls.csv", np.array([[0, 0, 1, 1, 0]] * 4), delimiter=",", fmt="%d")
    p = write(tmp_path, '[terrain]\nheightmap = "ground.npy"\ncell_size = 0.5\n'
              'class_map = "cls.csv"\n[terrain.classes.floor]\nid = 0\nmu = 0.8\n'
              "[terrain.classes.ice]\nid = 1\nmu = 0.1\n")
    hm = load_terrain(p)
    np.testing.assert_allclose(hm.friction([0.0, 1.0, 1.5, 2.0], 0.0, 0.9), [0.8, 0.1, 0.1, 0.8])
    assert dict(hm.friction_map.classes) == {"floor": 0.8, "ice": 0.1}
    # an ice patch on a plane: the grid is placed by cell_size and origin
    np.savetxt(tmp_path / "mu.csv", [[0.1, 0.1], [0.1, 0.1]], delimiter=",")
    pl = load_terrain(write(tmp_path, '[terrain]\nfriction_map = "mu.csv"\ncell_size = 1.0\n'
                            "origin = [3.0, 3.0]\n"))
    assert isinstance(pl, Plane) and not pl.is_plane
    np.testing.assert_allclose(pl.friction([0.0, 3.5], [0.0, 3.5], 0.7), [0.7, 0.1])


def test_analytic_types(tmp_path):
    st = load_terrain(write(tmp_path, '[terrain]\ntype = "step"\nheight = 0.09\n'
                            "distance = 2.0\ndirection_deg = 90.0\nwidth = 0.3\n"))
    assert isinstance(st, Step) and st.direction == pytest.approx(math.pi / 2)
    assert st.height(0.0, 2.15) == pytest.approx(0.09) and st.height(0.0, 2.6) == 0.0
    rp = load_terrain(write(tmp_path, '[terrain]\ntype = "ramp"\nslope_deg = 10.0\n'
                            "radius = 0.5\n"))
    assert isinstance(rp, Ramp) and rp.height(11.0, 0.0) == pytest.approx(math.tan(
        math.radians(10.0)) * 10.0)
    bm = load_terrain(write(tmp_path, '[terrain]\ntype = "bumps"\npattern = "random"\n'
                            "height = 0.02\nwavelength = 0.5\nseed = 3\n"))
    np.testing.assert_array_equal(bm.waves, Bumps.random(0.02, 0.5, seed=3).waves)
    assert load_terrain({"slope_deg": 5.0}) == Plane.from_degrees(5.0)


BAD = [
    ('heightmap = "nan.npy"\ncell_size = 1.0', r"terrain.heightmap\[1, 2\] = nan .*finite"),
    ('heightmap = "ground.npy"\ncell_size = 0.0', r"terrain.cell_size = 0.0: must be > 0"),
    ('heightmap = "ground.npy"\ncell_size = -1', r"terrain.cell_size = -1: must be > 0"),
    ('heightmap = "ground.npy"', "terrain.cell_size: missing"),
    ('heightmap = "ground.npy"\ncell_size = 1.0\nfriction_map = "small.csv"',
     r"terrain.friction_map: shape \(2, 2\).*must be the heightmap's \(4, 5\)"),
    ('heightmap = "ground.npy"\ncell_size = 1.0\nfriction_map = "neg.csv"',
     r"terrain.friction_map\[0, 1\] = -0.2: friction coefficients must be >= 0"),
    ('heightmap = "ground.npy"\ncell_size = 1.0\nslope = 3', r"unknown key 'slope'; allowed"),
    ('type = "hill"', r"terrain.type = 'hill': must be one of"),
    ('heightmap = "notgrid.csv"\ncell_size = 1.0', r"terrain.heightmap = .*not a grid"),
    ('heightmap = "cube.npy"\ncell_size = 1.0', r"3-D array of shape \(2, 2, 2\)"),
    ('heightmap = "ground.txt"\ncell_size = 1.0', r"unknown grid file type '.txt'"),
    ('heightmap = "missing.npy"\ncell_size = 1.0', r"missing.npy.*no such file"),
    ('heightmap = "ground.npy"\ncell_size = 1.0\norigin = [0.0]', r"terrain.origin = \[0.0\]"),
    ('type = "step"\nheight = 0.05\nedge_radius = 0.2', r"terrain.edge_radius = 0.2 m: too"),
    ('type = "step"\nheight = 0.05\nface_deg = 90.0', r"terrain.face_deg = 90: must be in"),
    ('type = "bumps"\nheight = 0.05\nwavelength = 1\npattern = "waves"', "terrain.pattern"),
    ('type = "bumps"\nheight = 0.05\nwavelength = 1\nseed = -1', "terrain.seed = -1"),
    ('slope_deg = 10\ncell_size = 1.0', "terrain.cell_size: only with a heightmap"),
    ('class_map = "small.csv"\ncell_size = 1.0', "terrain.classes: missing"),
]


@pytest.mark.parametrize(("body", "message"), BAD)
def test_bad_terrain_is_one_clear_error(tmp_path, ground, body, message):
    nan = ground.copy()
    nan[1, 2] = np.nan
    np.save(tmp_path / "nan.npy", nan)
    np.save(tmp_path / "cube.npy", np.zeros((2, 2, 2)))
    np.savetxt(tmp_path / "small.csv", np.ones((2, 2)), delimiter=",")
    np.savetxt(tmp_path / "neg.csv", np.where(np.arange(20).reshape(4, 5) == 1, -0.2, 0.5),
               delimiter=",")
    (tmp_path / "notgrid.csv").write_text("a,b\n1,2\n")
    (tmp_path / "ground.txt").write_text("1 2\n")
    p = write(tmp_path, f"[terrain]\n{body}\n")
    with pytest.raises(ss.ParameterError, match=message) as e:
        load_terrain(p)
    assert "terrain.toml" in str(e.value)  # the file is named


def test_scenario_with_a_heightmap_checks_the_start_and_the_plane_models_refuse_it(
        tmp_path, ground):
    p = write(tmp_path, 'name = "hm"\nduration = 1.0\n[terrain]\nheightmap = "ground.npy"\n'
              'cell_size = 0.5\n[initial]\nx = 5.0\n[inputs]\ntype = "constant"\nleft = 1.0\n'
              "right = 1.0\n", "scen.toml")
    sc = ss.scenarios.load(p)
    assert isinstance(sc.terrain, Heightmap)
    with pytest.raises(ss.ParameterError, match=r"initial position \(x, y\) = \(5, 0\) m is "
                       "off the terrain map"):
        ss.simulate(ss.pioneer3at(), sc)
    with pytest.raises(ss.ParameterError, match="model 'slip' runs on a plane with one µ only"):
        ss.simulate(ss.pioneer3at(), sc, initial=ss.scenarios.InitialState(x=1.0),
                    model="slip")


def test_cli_run_takes_a_terrain_file(tmp_path):
    """--terrain replaces the scenario's ground (a plane file here, so the plane model runs;
    its slope shows in the summary), and a bad file exits 2 with the key named."""
    p = write(tmp_path, "[terrain]\nslope_deg = 7.0\n")
    run = [sys.executable, "-m", "skidsteer.cli", "run", "straight", "--duration", "0.2",
           "--terrain"]
    out = subprocess.run([*run, str(p)], capture_output=True, text=True, check=False)
    assert out.returncode == 0, out.stderr
    assert "terrain slope 7.00°" in out.stdout
    bad = write(tmp_path, "[terrain]\nslope_deg = 7.0\nwobble = 1\n", "bad.toml")
    out = subprocess.run([*run, str(bad)], capture_output=True, text=True, check=False)
    assert out.returncode == 2 and "unknown key 'wobble'" in out.stderr


def test_worked_example_yard(tmp_path):
    """docs/terrain.md's worked example: a 16-bit greyscale PNG, 400 x 300 pixels at 2 cm, full
    brightness 0.35 m higher than black, bottom-left pixel at (-2, -3) m."""
    from PIL import Image

    rows, cols = 300, 400
    yy, xx = np.mgrid[0:rows, 0:cols]
    # brightest at the top-right pixel
    picture = (65535 * (xx / (cols - 1)) * (1 - yy / (rows - 1))).astype(np.uint16)
    Image.fromarray(picture).save(tmp_path / "yard.png")
    p = write(tmp_path, '[terrain]\nheightmap = "yard.png"\ncell_size = 0.02\n'
              "origin = [-2.0, -3.0]\nheight_scale = 0.35\n", "yard.toml")
    t = load_terrain(p)
    x0, x1, y0, y1 = t.extent
    assert (x0, y0) == (-2.0, -3.0)
    assert x1 == pytest.approx(5.98) and y1 == pytest.approx(2.98)
    # the picture's top-right pixel is the highest point: world (x1, y1), 0.35 m
    assert t.height(x1, y1) == pytest.approx(0.35, abs=1e-6)
    assert t.height(x0, y1) == pytest.approx(0.0, abs=1e-6)
    assert t.height(x1, y0) == pytest.approx(0.0, abs=1e-6)
    with pytest.raises(ss.ParameterError, match="off the terrain map"):
        ss.scenarios.prepare_run(None, "straight", terrain=t,
                                 initial=ss.scenarios.InitialState(x=-2.5))


def test_cli_runs_the_3d_model_on_a_heightmap_file_and_draws_it(tmp_path):
    """docs/terrain.md's worked example, step 2, on a small map: run --model body3d
    --terrain FILE --plot writes the terrain figure; the summary names the ground."""
    from skidsteer.models import MODELS

    if "body3d" not in MODELS:
        pytest.skip("the body3d model is not on this branch")
    np.save(tmp_path / "g.npy", np.zeros((21, 41)))
    p = write(tmp_path, '[terrain]\nheightmap = "g.npy"\ncell_size = 0.05\n'
              "origin = [-1.0, -0.5]\n")
    out = subprocess.run([sys.executable, "-m", "skidsteer.cli", "run", "--model", "body3d",
                          "--terrain", str(p), "--pid", "0.2", "0.2", "--duration", "0.1",
                          "--plot", str(tmp_path / "run.png")],
                         capture_output=True, text=True, check=False)
    assert out.returncode == 0, out.stderr
    assert "terrain heightmap 41x21 nodes" in out.stdout
    assert (tmp_path / "run.png").stat().st_size > 10_000
