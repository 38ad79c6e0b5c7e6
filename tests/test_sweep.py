"""Sweeps: resumable after an interruption, identical on a Dask cluster."""

import numpy as np
import pytest

import skidsteer as ss

pytest.importorskip("numba")
from skidsteer.workflows import sweep

SPEC = {"scenario": "curve", "samples": 12, "seed": 3,
        "parameters": {"tyre.friction_coefficient": {"distribution": "normal", "mean": 0.506,
                                                     "std": 0.02},
                       "mass.mass": {"distribution": "uniform", "low": 11.5, "high": 12.5}}}


class Interrupt(Exception):
    pass


def test_interrupted_sweep_resumes_without_recomputing(tmp_path):
    spec = sweep.check_spec(SPEC)
    full = sweep.run_sweep(spec, tmp_path / "full.csv", chunk=4)
    out = tmp_path / "part.csv"
    first: list[int] = []

    def stop_after_two(k):
        first.append(k)
        if len(first) == 2:
            raise Interrupt

    with pytest.raises(Interrupt):
        sweep.run_sweep(spec, out, chunk=4, on_chunk=stop_after_two)
    assert not out.exists()  # nothing half-written
    again: list[int] = []
    resumed = sweep.run_sweep(spec, out, chunk=4, on_chunk=again.append)
    assert sorted(first + again) == [0, 1, 2] and not set(first) & set(again)
    for k in full:
        np.testing.assert_array_equal(resumed[k], full[k])
    assert out.read_text() == (tmp_path / "full.csv").read_text()
    assert not (tmp_path / "part.csv.parts").exists()


def test_cli_sweep_writes_parquet_summary_and_plot(tmp_path, capsys):
    pytest.importorskip("pyarrow")
    spec = tmp_path / "spec.toml"
    spec.write_text('scenario = "curve"\nsamples = 4\n[parameters."tyre.friction_coefficient"]\n'
                    'distribution = "uniform"\nlow = 0.45\nhigh = 0.55\n')
    from skidsteer import cli

    rc = cli.main(["sweep", str(spec), "-o", str(tmp_path / "r.parquet"), "--seed", "1",
                   "--plot", str(tmp_path / "s.png")])
    assert rc == 0
    import pyarrow.parquet as pq

    assert pq.read_table(tmp_path / "r.parquet").num_rows == 4
    assert "end_x" in capsys.readouterr().out and (tmp_path / "s.png").stat().st_size > 0


def test_bad_spec_is_a_parameter_error():
    with pytest.raises(ss.ParameterError, match="distribution"):
        sweep.check_spec({**SPEC, "parameters": {"mass.mass": {"distribution": "cauchy"}}})
    with pytest.raises(ss.ParameterError, match="rtol = 0"):
        sweep.check_spec({**SPEC, "rtol": 0})


def test_dask_cluster_gives_the_local_results(tmp_path):
    distributed = pytest.importorskip("distributed")
    spec = sweep.check_spec(SPEC)
    local = sweep.run_sweep(spec, tmp_path / "local.csv", chunk=5)
    with distributed.LocalCluster(host="127.0.0.1", protocol="tcp", n_workers=1, processes=False,
                                  threads_per_worker=1, dashboard_address=None) as cluster:
        remote = sweep.run_sweep(spec, tmp_path / "dask.csv", chunk=5,
                                 scheduler=cluster.scheduler_address)
    for k in local:  # same samples, same compiled per-run code: bit-identical
        np.testing.assert_array_equal(remote[k], local[k])


@pytest.mark.parametrize("model,method", [("coulomb", "RK45"), ("slip", "ROS")])
def test_sweep_reports_progress_in_runs_for_every_batch_model(tmp_path, model, method):
    spec = sweep.check_spec({**SPEC, "samples": 6, "model": model, "method": method,
                             "rtol": 1e-4, "atol": 1e-7})
    calls: list[tuple[int, int]] = []
    cols = sweep.run_sweep(spec, tmp_path / "r.csv", chunk=4,
                           progress=lambda d, t: calls.append((d, t)))
    assert calls[0] == (0, 6) and calls[-1] == (6, 6)
    assert {t for _, t in calls} == {6}  # counted in runs, not chunks
    assert (4, 6) in calls  # the end of the first chunk (4 runs)
    assert [d for d, _ in calls] == sorted(d for d, _ in calls)
    assert np.all(np.isfinite(cols["end_x"]))




def test_a_temporary_output_left_by_a_killed_final_write_is_cleaned_by_the_next_run(tmp_path):
    """A sweep killed (SIGKILL) during its final write leaves the atomic write's temporary
    file beside the output (``.out.csv.XXXX.csv``); the next sweep on that output, holding
    its lock, removes it. Another output's temporary is left alone."""
    spec = sweep.check_spec({**SPEC, "samples": 2})
    out = tmp_path / "out.csv"
    stale = tmp_path / ".out.csv.k1ll3d.csv"
    other = tmp_path / ".other.csv.k1ll3d.csv"
    stale.write_text("half a table")
    other.write_text("another sweep's")
    sweep.run_sweep(spec, out, chunk=2)
    assert out.is_file() and not stale.exists() and other.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == [".other.csv.k1ll3d.csv", "out.csv"]


def test_a_full_disk_at_the_lock_leaves_nothing_behind(tmp_path, monkeypatch):
    """`sweep` left `out.parquet.parts/lock` on a full disk: the lock's id could not be
    written. The write failing with ENOSPC now removes the lock and the sidecar the sweep
    made, and the OSError (exit 4 on the command line) reaches the caller."""
    import errno

    real = sweep.os.fdopen

    class Full:
        def __init__(self, fd, mode):
            self.f = real(fd, mode)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.f.close()

        def write(self, text):
            raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(sweep.os, "fdopen", Full)
    with pytest.raises(OSError, match="No space"):
        sweep.run_sweep(sweep.check_spec({**SPEC, "samples": 2}), tmp_path / "out.csv", chunk=2)
    assert list(tmp_path.iterdir()) == []


def test_the_summary_is_over_the_runs_that_ran_and_names_the_others():
    cols = {"sample": np.arange(4), "end_x": np.array([1.0, 2.0, np.nan, 3.0]),
            "end_y": np.array([0.0, 0.0, np.nan, 0.0]),
            "end_yaw": np.array([0.1, 0.1, np.nan, 0.1]),
            "status": np.array(["ok", "ok", "stalled", "ok"]),
            "reason": np.array(["", "", "100001 evaluations (cap 100000) at t = 1 s of 5 s", ""])}
    text = sweep.summary({k: cols[k] for k in ("sample", *sweep.SUMMARY, "status", "reason")})
    assert "nan" not in text.split("runs not ok")[0]
    assert "1 of 4 runs not ok" in text and "sample 2: stalled, 100001 evaluations" in text
    assert f"{2.0:10.4f}" in text  # the mean of 1, 2, 3
