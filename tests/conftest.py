import importlib.util
import os
import signal
import subprocess
import sys

import pytest

import skidsteer as ss

# The interrupt tests (test_error_contract.py, test_sweep_faults.py) send SIGINT to commands
# they start, as a terminal would. A runner started in the background without job control
# (`cmd &` in a script, nohup) passes SIGINT on ignored; an ignored signal stays ignored
# across exec, and Python then installs no KeyboardInterrupt handler, so those tests would
# test the runner, not the command (seen 2026-12-24). A handler set here is reset to the
# default at exec: every command a test starts has SIGINT as from a terminal.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

HAS_NUMBA = importlib.util.find_spec("numba") is not None
"""numba is installed (the compiled backend's extra, skidsteer[fast])."""

# The compiled kernels the tests run, by model: compiled once, before pytest-xdist's workers
# start, in one process per group (about 45 s of numba compilation on an empty cache, 2 s
# from a warm one), instead of once in every worker that meets them.
PRECOMPILE = ({"slip": ("RK45", "ROS")},
              {"coulomb": ("RK45", "RK4"), "thesis-listing": ("RK45", "ode45")})


def pytest_configure(config):
    workers = getattr(config.option, "numprocesses", None)
    if hasattr(config, "workerinput") or not workers or workers in (0, 1):
        return  # a worker, or one process: each kernel is compiled once anyway
    if not HAS_NUMBA:
        return
    from skidsteer.progress import Steps

    code = "from skidsteer.backends.compiled import precompile; precompile({})"
    procs = [subprocess.Popen([sys.executable, "-c", code.format(repr(group))],
                              env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
             for group in PRECOMPILE]
    # a line a group as it finishes, so that the run does not look hung: about 45 s of
    # compilation on an empty cache, 2 s from a warm one
    with Steps() as steps:
        steps(0, len(procs), "precompiling the numba kernels (about 45 s on an empty cache)")
        for k, p in enumerate(procs, 1):
            if p.wait() != 0:
                raise pytest.UsageError("precompiling the numba kernels failed (see above)")
            steps(k, len(procs), f"precompiled {', '.join(PRECOMPILE[k - 1])}")


UNDER_MUTMUT = "MUTANT_UNDER_TEST" in os.environ
"""This pytest runs inside mutmut (docs/testing.md, "Mutation testing"), which sets the
variable in every run it starts (clean, stats, each mutant). There the mutated modules'
functions are mutmut's trampolines: numba cannot compile them, so the compiled backend is
not used (:func:`fast_backend` gives ``"scipy"``, its own tests are deselected in
``pyproject.toml``), and :func:`_plain_kernels_through_the_trampolines` runs
:mod:`skidsteer.integrate`'s plain-Python kernels."""


@pytest.fixture(autouse=True)
def _plain_kernels_through_the_trampolines(monkeypatch):
    """Under mutmut only: the plain-Python kernels of :func:`skidsteer.integrate.bind` run
    the mutated code.

    ``bind`` gives a plain kernel the model's ``deriv`` by cloning the kernel and its helpers
    with a copy of the module's globals in which ``deriv`` is the model's. A trampoline's
    clone still calls the module's own functions (the original or the active mutant, whose
    globals are the module's), so they met the placeholder ``deriv`` and every plain
    integration failed on the unmutated code. Here ``bind`` (the module's, mutated or not)
    still chooses and validates the kernel, and each call of it runs with the module's
    ``deriv`` (and ``jacobian``, where one is given) set to the model's for the call
    (restored after it, so nested integrations work). Outside mutmut, or where ``integrate``
    is not mutated, nothing is changed."""
    if not UNDER_MUTMUT:
        return
    from skidsteer import integrate

    if integrate.dp45.__globals__ is vars(integrate):
        return  # not wrapped: bind's clones work as they are
    real_bind = integrate.bind

    def bind(method, deriv_fn, *, compiled=False, key="", jacobian=None):
        kernel = real_bind(method, deriv_fn, compiled=compiled, key=key, jacobian=jacobian)
        if compiled:
            return kernel

        def run(*args):
            held = integrate.deriv, integrate.jacobian
            integrate.deriv = deriv_fn
            if jacobian is not None:  # else the module's own, jacobian_fd or its mutant
                integrate.jacobian = jacobian
            try:
                return kernel(*args)
            finally:
                integrate.deriv, integrate.jacobian = held

        return run

    monkeypatch.setattr(integrate, "bind", bind)


@pytest.fixture(scope="session")
def p3at():
    return ss.pioneer3at()


@pytest.fixture(scope="session")
def fast_backend():
    """The backend for checks that are about the model, not a backend: ``"compiled"`` where
    numba is installed, else ``"scipy"``. The same model source, its RK45 scipy's step for
    step (``test_fast.py::test_compiled_rk45_follows_the_reference_step_for_step``) and its
    ROS within 1 mm of scipy's LSODA on every built-in run, at a fiftieth of the time of the
    plain-Python ``coulomb`` model (whose massless wheels solve each side's rim speed by a
    root search at every evaluation) and a twenty-fifth of scipy's LSODA on ``slip``."""
    return "compiled" if HAS_NUMBA and not UNDER_MUTMUT else "scipy"
