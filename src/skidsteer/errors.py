"""The command line's one error path: every failure is one line ``error: ...`` on stderr.

Exit codes (:data:`EXIT`):

======  ==========================================================================
0       success
2       bad input: a file, field or option, its value and the rule it breaks
        (:class:`skidsteer.vehicle.ParameterError`, argparse's usage errors)
3       the simulation failed (:class:`skidsteer.backends.SimulationError`)
4       output or system error: a file that cannot be written (disk full, permission),
        a missing optional dependency, memory exhausted
130     interrupted (Ctrl-C, SIGINT)
143     terminated (SIGTERM, handled as SIGINT: the same clean-up, then 128 + 15)
1       an internal error (a bug: please report it with the ``--debug`` traceback)
======  ==========================================================================

No traceback is printed unless ``--debug`` is given (anywhere on the command line); with it,
the exception propagates as Python prints it.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
import warnings
from collections.abc import Callable, Sequence

from .vehicle import ParameterError

EXIT = {"ok": 0, "internal": 1, "input": 2, "simulation": 3, "system": 4, "interrupted": 130,
        "terminated": 143}


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the signal arrives as Ctrl-C's KeyboardInterrupt is, so that
    everything that cleans up after an interrupt (a sweep's parts and lock, temporary
    outputs) does so after a termination too."""


def _terminate(signum, frame):
    raise Terminated()


class _Redelivery:
    """Ctrl-C that a C callback swallowed, raised again at the next Python call or return
    outside that callback.

    Python cannot raise out of a ctypes callback: an exception there goes to
    ``sys.unraisablehook`` and the C caller goes on. numba's compiler runs Python in
    llvmlite's callbacks, so Ctrl-C during a compile was printed as a traceback there, and
    then either numba failed with its own error ("no compiled object yet", exit 1) or the
    compile went on and the interrupt was lost (``validate`` ran on for 23 s and exited 0;
    issue 25, 2026-12-24). :meth:`hook` takes the interrupt instead and arms a profile
    function on the main thread (``sys.setprofile``: called at every call and return of
    that thread), which raises ``KeyboardInterrupt`` at the first event outside the hook.
    Inside another callback it is swallowed again and re-armed; back in ordinary Python it
    propagates, and the command ends as interrupted (exit 130). Python unsets a profile
    function that raises, so it fires once. The command's own error handler and the end of
    :func:`run` set ``armed = False`` before anything else: an attribute store, not a call,
    so nothing fires after it; :meth:`restore` then puts back the profiler the user had set
    (``sys.getprofile()`` when the hook armed; it misses the events in between)."""

    def __init__(self) -> None:
        self.armed = False
        self.previous = None
        self.took = False

    def hook(self, unraisable_hook):
        def record(info) -> None:
            if not isinstance(info.exc_value, KeyboardInterrupt):
                unraisable_hook(info)
            elif threading.current_thread() is threading.main_thread() and not self.armed:
                if not self.took:
                    self.previous, self.took = sys.getprofile(), True
                self.armed = True
                sys.setprofile(self._fire)
        self._hook_code = record.__code__
        return record

    def _fire(self, frame, event, arg) -> None:
        if not self.armed or frame.f_code is self._hook_code:
            return
        self.armed = False
        raise KeyboardInterrupt

    def restore(self) -> None:
        if self.took:
            self.took = False
            sys.setprofile(self.previous)


_REDELIVERY = _Redelivery()


DEBUG = "--debug"


def classify(exc: BaseException) -> tuple[int, str]:
    """``(exit code, one-line message)`` for an exception reaching the command line."""
    if isinstance(exc, Terminated):
        return EXIT["terminated"], "terminated (SIGTERM)"
    if isinstance(exc, KeyboardInterrupt):
        return EXIT["interrupted"], "interrupted"
    if isinstance(exc, ParameterError):
        return EXIT["input"], str(exc)
    from .backends import SimulationError  # here: `skidsteer --version` loads no numpy

    if isinstance(exc, SimulationError):
        return EXIT["simulation"], f"simulation failed: {exc}"
    if isinstance(exc, MemoryError):
        return EXIT["system"], f"out of memory ({exc or 'allocation failed'})"
    if isinstance(exc, ImportError):
        return EXIT["system"], str(exc)
    if isinstance(exc, OSError):
        what = f"{str(exc.filename)!r}: " if exc.filename else ""
        return EXIT["system"], what + (exc.strerror or str(exc))
    return EXIT["internal"], (f"internal error: {type(exc).__name__}: {exc} (a bug; rerun with "
                              f"{DEBUG} for the traceback)")


def _one_line(message: str) -> str:
    return " ".join(str(message).split())


def _parser_error(parser: argparse.ArgumentParser) -> Callable[[str], None]:
    def error(message: str) -> None:
        raise ParameterError(f"{parser.prog}: {message} (see {parser.prog} --help)")
    return error


def _one_line_usage_errors(parser: argparse.ArgumentParser) -> None:
    """Make ``parser`` and its sub-parsers raise :class:`ParameterError` on a usage error
    (argparse prints the usage, a second line, and exits 2 itself otherwise)."""
    parser.error = _parser_error(parser)  # type: ignore[method-assign]
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in set(action.choices.values()):
                _one_line_usage_errors(sub)


def run(build_parser: Callable[[], argparse.ArgumentParser],
        argv: Sequence[str] | None = None) -> int:
    """Parse ``argv`` with ``build_parser()`` and run ``args.func(args)``; every failure becomes
    one ``error: ...`` line and its exit code (module docstring)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = DEBUG in argv
    argv = [a for a in argv if a != DEBUG]
    try:  # only the main thread may set a handler (a command run from a thread keeps its own)
        previous = signal.signal(signal.SIGTERM, _terminate)
    except ValueError:
        previous = None
    hook, sys.unraisablehook = sys.unraisablehook, _REDELIVERY.hook(sys.unraisablehook)
    try:
        with warnings.catch_warnings():
            warnings.showwarning = _one_line_warning
            return _run(build_parser, argv, debug)
    finally:
        _REDELIVERY.armed = False  # first: no call before it (_Redelivery)
        _REDELIVERY.restore()
        sys.unraisablehook = hook
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _one_line_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """A Python warning (numpy's overflow, a library's deprecation) as one ``warning:`` line
    on stderr, without the source line Python prints under it."""
    print(f"warning: {_one_line(str(message))} ({category.__name__})", file=sys.stderr)


def _run(build_parser, argv, debug) -> int:
    try:
        parser = build_parser()
        parser.add_argument(DEBUG, action="store_true",
                            help="show the Python traceback of an error (anywhere on the line)")
        _one_line_usage_errors(parser)
        args = parser.parse_args(argv)
        return int(args.func(args) or 0)
    except SystemExit as e:  # --help, --version
        return e.code if isinstance(e.code, int) else 0
    except BaseException as e:
        _REDELIVERY.armed = False  # first: nothing fires in the handler (_Redelivery)
        if debug:
            raise
        code, message = classify(e)
        try:
            sys.stdout.flush()
        except (OSError, ValueError):
            pass
        print(f"error: {_one_line(message)}", file=sys.stderr)
        return code
