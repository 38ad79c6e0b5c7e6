#!/usr/bin/env python3
"""Triage of mutants after a ``.ci/mutation`` run (docs/testing.md): each mutant named in a
file is made active in turn (mutmut's ``set_mutant_under_test``, in this one process) and
the chosen test functions of one test module are called directly with every case of their
``parametrize`` marks (cases marked xfail skipped; the fixtures ``p3at`` and ``monkeypatch``
only, by parameter name, and conftest's autouse wrapper of ``integrate``'s plain kernels
around every call), so a mutant costs milliseconds instead of a pytest start. Not a replacement for ``mutmut run``: it is
how the survivors and the sampled timeouts in docs/testing.md were checked against tests
written after the run. Each line of OUT: ``NAME survived|killed:<error>|slow SECONDS``
(slow: past 30 s). The unmutated code must pass first.

Usage, from the repository root after a run (``mutants/`` present, tests copied in)::

    cp -r tests/. mutants/tests/ && cd mutants && PYTHONPATH=$PWD/src \
        python ../.ci/mutation_triage.py NAMES OUT test_model_terms test_a test_b ...
"""
import inspect
import itertools
import os
import signal
import sys
import time

sys.path.insert(0, "tests")
names_file, out_file, modname = sys.argv[1], sys.argv[2], sys.argv[3]
funcs = sys.argv[4:]
import importlib

import pytest
from mutmut.mutation.trampoline import set_mutant_under_test

import skidsteer as ss

os.environ.setdefault("MUTANT_UNDER_TEST", "")  # conftest's mutmut-only wrapper applies
import conftest

mod = importlib.import_module(modname)
p3at = ss.pioneer3at()
wrap_kernels = conftest._plain_kernels_through_the_trampolines._get_wrapped_function()


def call(fn, kw):
    """Call test ``fn`` with the fixtures it names (``p3at``, ``monkeypatch``) and ``kw``."""
    with pytest.MonkeyPatch.context() as mp:
        wrap_kernels(mp)
        fixtures = {"p3at": p3at, "monkeypatch": mp}
        args = {n: fixtures[n] for n in inspect.signature(fn).parameters if n not in kw}
        fn(**args, **kw)

def cases(fn):
    marks = [m for m in getattr(fn, "pytestmark", []) if m.name == "parametrize"]
    lists = []
    for m in marks:
        argnames = [a.strip() for a in m.args[0].split(",")] if isinstance(m.args[0], str) else list(m.args[0])
        vals = []
        for v in m.args[1]:
            if hasattr(v, "values") and hasattr(v, "marks"):
                if v.marks:
                    continue
                v = v.values
            if len(argnames) == 1 and not (hasattr(v, "values") and hasattr(v, "marks")):
                v = v if isinstance(v, tuple) and len(v) == 1 else (v,)
            vals.append(dict(zip(argnames, v)))
        lists.append(vals)
    for combo in itertools.product(*lists):
        kw = {}
        for d in combo:
            kw.update(d)
        yield kw

class Slow(Exception):
    pass

def alarm(*_):
    raise Slow()

signal.signal(signal.SIGALRM, alarm)
tests = [(f, kw) for f in funcs for kw in cases(getattr(mod, f))]
# sanity on the original code
set_mutant_under_test("")
for f, kw in tests:
    call(getattr(mod, f), kw)
with open(names_file) as f:
    names = [line.strip() for line in f if line.strip()]
out = open(out_file, "a")  # noqa: SIM115  (kept open for the whole loop, flushed per line)
for name in names:
    set_mutant_under_test(name)
    t0 = time.time()
    res = "survived"
    signal.alarm(30)
    try:
        for f, kw in tests:
            call(getattr(mod, f), kw)
    except Slow:
        res = "slow"
    except BaseException as e:  # noqa: BLE001  (a mutant may raise anything: it is killed)
        res = "killed:" + type(e).__name__
    finally:
        signal.alarm(0)
    out.write(f"{name} {res} {time.time() - t0:.2f}\n"); out.flush()
