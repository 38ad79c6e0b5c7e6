"""Issue 14, items 2, 6 and 13, and the interruption contract: a sweep killed (SIGINT,
SIGKILL) at a random point and resumed equals the uninterrupted one, or, if an input changed
in between, the resumption is refused; nothing half-written is ever used or left behind."""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import tomli_w

import skidsteer as ss

pytest.importorskip("numba")
from skidsteer import vehicle as vh
from skidsteer.workflows import sweep

SCENARIO = 'name = "short"\nduration = 0.3\n[inputs]\ntype = "constant"\nleft = -5.0\nright = 9.0\n'


def inputs(tmp_path: Path, samples: int = 6) -> Path:
    """A small sweep spec with its own vehicle and scenario files (short runs)."""
    (tmp_path / "sc.toml").write_text(SCENARIO, encoding="utf-8")
    (tmp_path / "robot.toml").write_text(tomli_w.dumps(vh.to_dict(ss.pioneer3at())),
                                         encoding="utf-8")
    spec = tmp_path / "spec.toml"
    spec.write_text(f'scenario = "sc.toml"\nvehicle = "robot.toml"\nsamples = {samples}\n'
                    'seed = 7\n[parameters."tyre.friction_coefficient"]\n'
                    'distribution = "normal"\nmean = 0.506\nstd = 0.02\n', encoding="utf-8")
    return spec


class Stop(Exception):
    pass


def stop_after(n):
    seen = []

    def on_chunk(k):
        seen.append(k)
        if len(seen) == n:
            raise Stop
    return on_chunk


def test_item2_resume_is_keyed_on_file_contents(tmp_path):
    spec_path = inputs(tmp_path)
    spec = sweep.load_spec(spec_path)
    full = sweep.run_sweep(spec, tmp_path / "full.csv", chunk=2)
    out = tmp_path / "r.csv"
    with pytest.raises(Stop):
        sweep.run_sweep(spec, out, chunk=2, on_chunk=stop_after(1))
    # same paths, new contents: the vehicle's mass and the scenario's torques
    robot = tmp_path / "robot.toml"
    robot.write_text(robot.read_text().replace("mass = ", "mass = 1", 1), encoding="utf-8")
    with pytest.raises(ss.ParameterError, match="contents of the vehicle or scenario changed"):
        sweep.run_sweep(sweep.load_spec(spec_path), out, chunk=2)
    robot.write_text(tomli_w.dumps(vh.to_dict(ss.pioneer3at())), encoding="utf-8")
    (tmp_path / "sc.toml").write_text(SCENARIO.replace("9.0", "8.0"), encoding="utf-8")
    with pytest.raises(ss.ParameterError, match="contents of the vehicle or scenario changed"):
        sweep.run_sweep(sweep.load_spec(spec_path), out, chunk=2)
    # restored: the resumption completes, bit-identical to the uninterrupted sweep
    (tmp_path / "sc.toml").write_text(SCENARIO, encoding="utf-8")
    again = sweep.run_sweep(sweep.load_spec(spec_path), out, chunk=2)
    for k in full:
        np.testing.assert_array_equal(again[k], full[k])
    assert out.read_bytes() == (tmp_path / "full.csv").read_bytes()


def test_item6_and_13_corrected_retry_and_truncated_chunk(tmp_path):
    spec_path = inputs(tmp_path, samples=4)
    spec = sweep.load_spec(spec_path)
    full = sweep.run_sweep(spec, tmp_path / "full.csv", chunk=2)
    out = tmp_path / "r.csv"
    parts = tmp_path / "r.csv.parts"
    # a sidecar with another sweep's stamp but no chunks (a failed start) does not block
    parts.mkdir()
    (parts / "fingerprint").write_text("another sweep")
    with pytest.raises(Stop):
        sweep.run_sweep(spec, out, chunk=2, on_chunk=stop_after(1))
    chunk = parts / "chunk-000000.npz"
    chunk.write_bytes(chunk.read_bytes()[:100])  # cut short, as by a crash mid-write
    (parts / ".chunk-000001.npz.x.npz").write_bytes(b"left by a killed run")
    again = sweep.run_sweep(spec, out, chunk=2)
    for k in full:
        np.testing.assert_array_equal(again[k], full[k])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["full.csv", "r.csv", "robot.toml",
                                                         "sc.toml", "spec.toml"]


def _start(spec: Path, out: Path) -> subprocess.Popen:
    # the package this process imports (installed or the source tree): its compiled kernels
    # are in that copy's cache
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    return subprocess.Popen([sys.executable, "-m", "skidsteer.cli", "sweep", str(spec), "-o",
                             str(out), "--chunk", "1"], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def _kill_after_chunks(proc, parts: Path, chunks: int, sig) -> tuple[int, str]:
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and proc.poll() is None:
        if len(list(parts.glob("chunk-*.npz"))) >= chunks:
            break
        time.sleep(0.02)
    if proc.poll() is None:
        proc.send_signal(sig)
    try:
        _, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()  # a failed interrupt leaves no sweep running on
        proc.communicate()
        raise
    return proc.returncode, err


def test_sweep_killed_at_random_points_resumes_identically_or_refuses(tmp_path):
    rng = random.Random(14)  # the kill points are random, and reproducible
    spec = inputs(tmp_path, samples=8)
    full = sweep.run_sweep(sweep.load_spec(spec), tmp_path / "full.csv", chunk=1)
    out, parts = tmp_path / "r.csv", tmp_path / "r.csv.parts"
    rc, err = _kill_after_chunks(_start(spec, out), parts, rng.randint(1, 2), signal.SIGINT)
    if rc != 0:  # the sweep may have finished before the signal arrived
        assert rc == 130, err
        assert err.splitlines()[-1] == "error: interrupted" and "Traceback" not in err
        assert not out.exists()
    rc, err = _kill_after_chunks(_start(spec, out), parts, rng.randint(3, 4), signal.SIGKILL)
    assert rc in (0, -signal.SIGKILL), err
    if rc != 0:
        assert not out.exists()
        robot = tmp_path / "robot.toml"
        edited = robot.read_text()
        robot.write_text(edited.replace("mass = ", "mass = 1", 1), encoding="utf-8")
        with pytest.raises(ss.ParameterError, match="different sweep"):
            sweep.run_sweep(sweep.load_spec(spec), out, chunk=1)
        robot.write_text(edited, encoding="utf-8")
        sweep.run_sweep(sweep.load_spec(spec), out, chunk=1)  # the lock of the killed run
    assert out.read_bytes() == (tmp_path / "full.csv").read_bytes()
    assert not parts.exists() and full["sample"].size == 8


def test_ctrl_c_while_the_sidecar_is_removed_leaves_nothing_half_deleted(tmp_path, monkeypatch):
    """SIGINT arriving while the finished sweep removes its ``.parts`` sidecar used to stop the
    removal half way (some chunks gone, the lock and fingerprint left: issue 25). The signal
    now waits for the removal: the sweep still ends by KeyboardInterrupt, the output is
    written and no sidecar is left. The signal is sent from inside the removal, after its
    first file, so the test does not depend on timing."""
    spec = inputs(tmp_path, samples=4)
    out, parts = tmp_path / "r.csv", tmp_path / "r.csv.parts"
    real = sweep.shutil.rmtree

    def interrupted_rmtree(path, *args, **kwargs):
        first = min(Path(path).iterdir())
        first.unlink()
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.1)  # the handler runs here: without the hold, KeyboardInterrupt
        real(path, *args, **kwargs)

    monkeypatch.setattr(sweep.shutil, "rmtree", interrupted_rmtree)
    with pytest.raises(KeyboardInterrupt):
        sweep.run_sweep(sweep.load_spec(spec), out, chunk=1)
    assert out.exists() and not parts.exists()
