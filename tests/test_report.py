"""The HTML report: structure, embedded figures, the CLI, and rendering in headless Chromium."""

import argparse
import base64
import dataclasses
import io
import os
import shutil
import struct
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
from matplotlib import image as mpimg

import skidsteer as ss
from skidsteer.vehicle import dumps
from skidsteer.views import report
from skidsteer.workflows import validate
from skidsteer.workflows.cli import add_report

SLIP = "slip:friction-circle"
MODELS = ("coulomb", SLIP)
FIGURES = ["fig-validation", *(f"fig-{run}-{kind}" for run in ("straight", "curve", "incline")
                               for kind in ("paths", "velocities"))]

# Chromium's start plus layout of a ~0.5 MB page takes a few seconds; the margin is for a slow
# CI machine, the timeout only for a browser that hangs.
CHROMIUM_TIMEOUT_S = 120
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                  "--no-first-run", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync", "--hide-scrollbars"]


class Page(HTMLParser):
    """Tags (with attributes) in document order, and the text inside each element with an id."""

    def __init__(self, text: str):
        super().__init__()
        self.tags: list[tuple[str, dict]] = []
        self.text_by_id: dict[str, str] = {}
        self._open: list[str | None] = []
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.tags.append((tag, a))
        if tag not in ("img", "meta", "br", "link"):  # void elements never close
            self._open.append(a.get("id"))
            if a.get("id"):
                self.text_by_id[a["id"]] = ""

    def handle_endtag(self, tag):
        if self._open:
            self._open.pop()

    def handle_data(self, data):
        for i in self._open:
            if i:
                self.text_by_id[i] += data

    def find(self, tag, **attrs):
        """Attributes of every ``tag`` element whose attributes include ``attrs``."""
        return [a for t, a in self.tags
                if t == tag and all(a.get(k) == v for k, v in attrs.items())]

    def figure_images(self) -> dict[str, str]:
        """``{figure id: img src}`` for each figure, in order."""
        out, current = {}, None
        for t, a in self.tags:
            if t == "figure":
                current = a.get("id")
            elif t == "img" and current:
                out[current] = a.get("src", "")
        return out


def _row_cells(text: str, quantity: str) -> list[str]:
    """Text of each cell of the validation table's row for ``quantity``."""

    class Cells(HTMLParser):
        def __init__(self):
            super().__init__()
            self.rows, self._cell = [], None

        def handle_starttag(self, tag, attrs):
            if tag == "tr":
                self.rows.append([])
            elif tag == "td":
                self._cell = ""

        def handle_endtag(self, tag):
            if tag == "td":
                self.rows[-1].append(self._cell)
                self._cell = None

        def handle_data(self, data):
            if self._cell is not None:
                self._cell += data

    p = Cells()
    p.feed(text[text.index('<table id="validation">'):])
    return next(r for r in p.rows if len(r) > 1 and r[1] == quantity)


def _png(uri: str) -> bytes:
    prefix = "data:image/png;base64,"
    assert uri.startswith(prefix)
    return base64.b64decode(uri[len(prefix):], validate=True)


def _check_png(data: bytes) -> np.ndarray:
    """A valid PNG of a real figure: signature, a sensible size, and decodable pixels."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = struct.unpack(">II", data[16:24])  # IHDR, right after the signature
    # the figures are 8-9 in wide at 110 dpi (~900 px); 300 px would already be a broken figure
    assert width >= 300 and height >= 300
    pixels = mpimg.imread(io.BytesIO(data), format="png")
    assert pixels.shape[:2] == (height, width)
    return pixels


def _distinct(pixels: np.ndarray) -> int:
    """Number of distinct RGB colours."""
    rgb = np.round(pixels[..., :3] * 255).astype(np.int64)
    return len(np.unique(rgb[..., 0] << 16 | rgb[..., 1] << 8 | rgb[..., 2]))


def _saturated(pixels: np.ndarray) -> int:
    """Number of strongly coloured pixels: the figures' data lines, not grey text or grids."""
    rgb = pixels[..., :3]
    return int(((rgb.max(axis=-1) - rgb.min(axis=-1)) > 0.4).sum())


@pytest.fixture(scope="module")
def small():
    vehicle = ss.pioneer3at()
    trajectories: dict = {}
    rows = validate.validation_rows(vehicle, models=MODELS, trajectories=trajectories)
    return vehicle, rows, trajectories


@pytest.fixture(scope="module")
def page_text(small):
    return report.build_html(*small)


def test_page_has_the_table_every_figure_and_the_vehicle(small, page_text):
    vehicle, rows, _ = small
    page = Page(page_text)
    assert page_text.startswith("<!DOCTYPE html>")
    table = page.text_by_id["validation"]
    for head in ("basis", "target", "thesis MATLAB", "thesis ADAMS", *MODELS):
        assert head in table
    # one body row per validation row, plus the header row
    assert len(page.find("tr")) == len(rows) + 1
    marker, cg = (r for r in rows if r.run == "curve")
    value, res = marker.models[SLIP], marker.residuals[SLIP]
    assert "4.620" in table
    assert f"{value:.3f} ({marker.error(value):+.1f}%) rms {1000 * res:.2g} mm" in table
    # the inferred CG circle: both inferences shown, the model's value without an error
    cells = _row_cells(page_text, "cg_circle_diameter")
    assert cells[2:4] == ["0.320; centre abeam the CG 0.630", "inferred"]
    assert cells[-1] == f"{cg.models[SLIP]:.3f} rms {1000 * cg.residuals[SLIP]:.2g} mm"
    assert "%" not in "".join(cells[4:])
    assert list(page.figure_images()) == FIGURES
    for fig_id in FIGURES:
        assert len(page.text_by_id[fig_id].strip()) > 80  # every figure has a real caption
    curve = page.text_by_id["fig-curve-paths"]
    assert "0.78 m" in curve and "not recorded" in curve and "steady" in curve
    assert "4.62 m" in page.text_by_id["fig-straight-paths"]
    assert "2.54 m" in page.text_by_id["fig-incline-paths"]
    assert page.text_by_id["vehicle-toml"] == dumps(vehicle)
    assert not page.find("table", id="predictions")


def test_page_is_self_contained(page_text):
    page = Page(page_text)
    assert not page.find("script") and not page.find("link") and not page.find("iframe")
    for _, attrs in page.tags:
        for key in ("src", "href", "data", "srcset"):
            if key in attrs:
                assert attrs[key].startswith(("data:image/png;base64,", "#")), attrs[key]
    assert "url(" not in page_text and "@import" not in page_text
    assert "http://" not in page_text and "https://" not in page_text


def test_embedded_figures_are_real_pngs(page_text):
    for fig_id, src in Page(page_text).figure_images().items():
        pixels = _check_png(_png(src))
        # the data lines are coloured: each figure here has 3700-17000 such pixels, an empty
        # axes with its labels, title and grid none (measured when this test was written)
        assert _saturated(pixels) > 1000, fig_id


def test_predictions_add_their_tables():
    pred = validate.Prediction(
        law="anisotropic", calibrated_on=("straight", "curve"),
        fitted={"stall_torque": 1.234567, "lateral_friction": 0.05},
        fit_errors={"straight": 0.1, "curve": -0.2}, predicted={"incline": 2.6},
        predicted_errors={"incline": 2.362}, at_bound=["lateral_friction"])
    page = Page(report.build_html(ss.pioneer3at(), [], {}, [pred]))
    preds = page.text_by_id["predictions"]
    assert "straight + curve" in preds and "incline 2.600 m (+2.4%)" in preds
    assert "lateral_friction 0.05 (bound)" in preds
    fitted = page.text_by_id["fitted"]
    assert "1.23457" in fitted and "motor.winding_resistance" in fitted and "N*m" in fitted
    assert "0.05 (at bound)" in fitted


def test_a_stalled_variant_is_marked_and_named_in_the_captions(small):
    vehicle, rows, trajectories = small
    rows = [dataclasses.replace(r, models=dict(r.models), failures=dict(r.failures))
            for r in rows if r.run == "straight"]
    rows[0].models["slip:friction-circle"] = None
    rows[0].failures["slip:friction-circle"] = "solver stalled: test"
    results = {**trajectories["straight"],
               "slip:friction-circle": ss.SimulationError("solver stalled: test")}
    page = Page(report.build_html(vehicle, rows, {"straight": results}))
    assert "stalled" in page.text_by_id["validation"]
    assert list(page.figure_images()) == ["fig-validation", "fig-straight-paths",
                                          "fig-straight-velocities"]
    for fig_id in ("fig-straight-paths", "fig-straight-velocities"):
        assert "Not drawn: slip:friction-circle (stalled: solver stalled: test)" in (
            page.text_by_id[fig_id])


def _cli(argv):
    parser = argparse.ArgumentParser()
    add_report(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    return args.func(args)


def test_cli_writes_the_full_report_atomically(tmp_path, capsys):
    out = tmp_path / "report.html"
    assert _cli(["report", "-o", str(out), "--no-predict"]) == 0
    assert [p.name for p in tmp_path.iterdir()] == ["report.html"]  # no temporary left over
    page = Page(out.read_text(encoding="utf-8"))
    table = page.text_by_id["validation"]
    assert all(v in table for v in validate.VARIANTS)
    assert list(page.figure_images()) == FIGURES
    assert f"wrote {out}" in capsys.readouterr().out


def test_cli_rejects_a_missing_directory_before_simulating(tmp_path):
    with pytest.raises(ss.ParameterError, match="does not exist"):
        _cli(["report", "-o", str(tmp_path / "no" / "report.html"), "--no-predict"])


# .ci/run sets this: there, a missing browser is a CI failure, not a reason to skip.
REQUIRE_CHROMIUM = "SKIDSTEER_REQUIRE_CHROMIUM"


def _chromium_executable() -> str:
    """Path of ``chromium``; skip without it, or fail if ``$SKIDSTEER_REQUIRE_CHROMIUM=1``."""
    exe = shutil.which("chromium")
    if exe is None:
        message = "chromium not installed (Debian: apt-get install chromium)"
        if os.environ.get(REQUIRE_CHROMIUM) == "1":
            pytest.fail(f"{message}, and {REQUIRE_CHROMIUM}=1 requires it")
        pytest.skip(message)
    return exe


def _chromium(tmp_path, *args) -> subprocess.CompletedProcess:
    exe = _chromium_executable()
    profile = tmp_path / "profile"
    profile.mkdir(exist_ok=True)
    return subprocess.run([exe, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", *args],
                          capture_output=True, text=True, timeout=CHROMIUM_TIMEOUT_S,
                          check=True)


def test_chromium_renders_the_table_and_every_figure(tmp_path, page_text):
    html_file = tmp_path / "report.html"
    html_file.write_text(page_text, encoding="utf-8")
    url = html_file.as_uri()

    dom = Page(_chromium(tmp_path, "--dump-dom", url).stdout)
    assert "coulomb" in dom.text_by_id["validation"]
    images = dom.figure_images()
    assert list(images) == FIGURES
    for src in images.values():
        _check_png(_png(src))

    shot = tmp_path / "shot.png"
    _chromium(tmp_path, f"--screenshot={shot}", "--window-size=1280,2400", url)
    pixels = _check_png(shot.read_bytes())
    # measured when this test was written: this page ~1200 colours and ~18000 saturated
    # pixels; a blank page 34 and 0; the page with every image corrupted ~340 and ~160 (the
    # broken-image icons). The thresholds sit between, so they show that the page was laid out
    # and that the embedded figures were decoded and painted.
    assert _distinct(pixels) > 600
    assert _saturated(pixels) > 2000


def test_missing_chromium_skips_locally_but_fails_where_required(monkeypatch):
    monkeypatch.setattr(shutil, "which", lambda name: None)
    monkeypatch.delenv(REQUIRE_CHROMIUM, raising=False)
    with pytest.raises(pytest.skip.Exception):
        _chromium_executable()
    monkeypatch.setenv(REQUIRE_CHROMIUM, "1")
    with pytest.raises(pytest.fail.Exception, match="SKIDSTEER_REQUIRE_CHROMIUM=1 requires"):
        _chromium_executable()


CI_RUN = Path(__file__).resolve().parents[1] / ".ci" / "run"


def _ci_run_with_stubs(tmp_path, apt_get_rc: int, chromium_appears: bool):
    """Run .ci/run with PATH holding only stubs: apt-get (exit ``apt_get_rc``; on success it
    creates ``chromium`` if ``chromium_appears``) and python3, which records that it ran and
    exits 1, so the README's test command stops there (no venv, pip or pytest is run)."""
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    (bin_dir / "dirname").symlink_to(shutil.which("dirname"))
    chromium = bin_dir / "chromium"
    # only shell built-ins and absolute paths: PATH holds nothing but the stubs
    make_chromium = (f"{{ printf '#!/bin/sh\\n' > {chromium}; "
                     f"{shutil.which('chmod')} +x {chromium}; }}" if chromium_appears else ":")
    stubs = {"apt-get": f"#!/bin/sh\n[ \"$1\" = install ] && {make_chromium}\nexit {apt_get_rc}\n",
             "python3": f"#!/bin/sh\n: > {tmp_path}/python3-ran\nexit 1\n"}
    for name, text in stubs.items():
        (bin_dir / name).write_text(text)
        (bin_dir / name).chmod(0o755)
    bash = shutil.which("bash")
    return subprocess.run([bash, str(CI_RUN)], env={"PATH": str(bin_dir)}, check=False,
                          capture_output=True, text=True, timeout=60)


def test_ci_fails_when_chromium_cannot_be_installed(tmp_path):
    done = _ci_run_with_stubs(tmp_path, apt_get_rc=100, chromium_appears=False)
    assert done.returncode != 0
    assert "could not install chromium" in done.stderr
    assert not (tmp_path / "python3-ran").exists()  # stopped before the tests ran


def test_ci_fails_when_the_install_leaves_no_chromium(tmp_path):
    done = _ci_run_with_stubs(tmp_path, apt_get_rc=0, chromium_appears=False)
    assert done.returncode != 0
    assert "not on PATH" in done.stderr
    assert not (tmp_path / "python3-ran").exists()


def test_ci_goes_on_to_the_tests_once_chromium_is_installed(tmp_path):
    done = _ci_run_with_stubs(tmp_path, apt_get_rc=0, chromium_appears=True)
    assert "chromium" not in done.stderr
    assert (tmp_path / "python3-ran").exists()  # reached the README's test command


def test_terrain_runs_add_the_terrain_section(small):
    """A run on ground other than a plane gets a table row (its ground, the height range under
    the CG, the largest roll and pitch) and an embedded figure; without one there is none."""
    import dataclasses

    from skidsteer.physics.terrain import Bumps

    vehicle, rows, trajectories = small
    tr = ss.simulate(vehicle, "straight", duration=0.5)
    ground = Bumps.sine(0.02, 0.8)
    pose = tr.pose.copy()
    pose[:, 4] = np.radians(np.linspace(0.0, -4.0, len(pose)))  # pitch reaching -4°
    tr = dataclasses.replace(tr, terrain=ground, pose=pose)
    text = report.build_html(vehicle, rows, trajectories, terrain_runs={"bumpy": tr})
    page = Page(text)
    table = page.text_by_id["terrain-table"]
    z = ground.height(pose[:, 0], pose[:, 1])
    assert "sine bumps 0.02 m" in table and f"{z.min():.3f} – {z.max():.3f}" in table
    terrain_html = text[text.index('<table id="terrain-table">'):]
    assert "<td>4.0</td>" in terrain_html[:terrain_html.index("</table>")]  # max |pitch|
    assert "fig-terrain-0" in page.figure_images()
    assert _saturated(_check_png(_png(page.figure_images()["fig-terrain-0"]))) > 1000
    assert "terrain-table" not in report.build_html(vehicle, rows, trajectories)
