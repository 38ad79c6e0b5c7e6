"""Input files read safely and output files written atomically, for every command.

An input is a regular UTF-8 file of at most :data:`MAX_INPUT_BYTES` (a FIFO or a device is
refused, not read); every error names the file (:func:`in_file`). An output is written to a
temporary file beside it and renamed into place (:func:`atomic_output`), so that an
interrupted command leaves the old file or none, never half a file; :func:`check_output`
checks its directory and suffix before any work.
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
import tomllib
from pathlib import Path
from typing import Any

from .params import ParameterError

MAX_INPUT_BYTES = 64 * 2**20
"""Largest input text file read, bytes (64 MiB): a vehicle, scenario, torque or waypoint
file is kilobytes, a long torque CSV megabytes; a larger one is refused, not read."""

def read_text(path: str | os.PathLike, what: str) -> str:
    """The text of an input file: UTF-8, a leading byte-order mark dropped. A missing file, a
    directory, anything but a regular file (a FIFO, which would block with no writer, or a
    device such as ``/dev/zero``, which never ends), a file over :data:`MAX_INPUT_BYTES` or
    bytes that are not UTF-8 are a :class:`ParameterError` naming the file."""
    p = Path(path)
    if p.is_dir():
        raise ParameterError(f"{what} {str(p)!r}: is a directory, not a file")
    try:
        mode = p.stat().st_mode
    except FileNotFoundError:
        raise ParameterError(f"{what} {str(p)!r}: not found") from None
    if not stat.S_ISREG(mode):
        raise ParameterError(f"{what} {str(p)!r}: not a regular file (a pipe, socket or "
                             "device); give a file")
    with open(p, "rb") as f:
        data = f.read(MAX_INPUT_BYTES + 1)
    if len(data) > MAX_INPUT_BYTES:
        raise ParameterError(f"{what} {str(p)!r}: larger than {MAX_INPUT_BYTES // 2**20} MiB, "
                             "the limit of an input file")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise ParameterError(f"{what} {str(p)!r}: byte {e.start} "
                             f"({data[e.start:e.start + 1]!r}) is not UTF-8; save the file "
                             "as UTF-8 text") from None

def read_toml(path: str | os.PathLike, what: str) -> dict[str, Any]:
    """Parse a TOML file (:func:`read_text`); a malformed file is a :class:`ParameterError`
    naming it."""
    p = Path(path)
    text = read_text(p, f"{what} file")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ParameterError(f"{what} file {str(p)!r}: not valid TOML ({e})") from None
    except ValueError as e:  # Python's int() refuses over 4300 digits, inside tomllib
        raise ParameterError(f"{what} file {str(p)!r}: an integer too long to read ({e})"
                             ) from None
    for key, v in _integers(data):
        if not -2**63 <= v < 2**63:
            # the size by its bits: a float() or str() of the value may itself fail
            raise ParameterError(f"{what} file {str(p)!r}: {key}: an integer of "
                                 f"{v.bit_length()} bits, past TOML's 64-bit range (±9.2e18), "
                                 "which TOML 1.0 says a reader must refuse; give a number "
                                 "in range")
    return data


def _integers(value, key: str = ""):
    """(dotted key, value) of every integer in parsed TOML (tables and arrays, depth first);
    tomllib reads integers of any size, the TOML 1.0 spec allows 64-bit ones only."""
    if isinstance(value, dict):
        for k, v in value.items():
            yield from _integers(v, f"{key}.{k}" if key else k)
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from _integers(v, f"{key}[{i}]")
    elif isinstance(value, int) and not isinstance(value, bool):
        yield key, value

@contextlib.contextmanager
def in_file(path: str | os.PathLike, what: str):
    """Prefix a :class:`ParameterError` raised inside with ``WHAT file 'PATH': `` (unless it
    names the file already), so that every error of a file's content says which file."""
    label = f"{what} file {str(path)!r}"
    try:
        yield
    except ParameterError as e:
        if str(path) in str(e):
            raise
        raise type(e)(f"{label}: {e}") from None

@contextlib.contextmanager
def atomic_output(path: str | os.PathLike, suffix: str = ".tmp"):
    """Yield a temporary path beside ``path``; on success it is flushed to disk (fsync) and
    replaces ``path``, on any error it is removed, so ``path`` is never half-written. The file
    gets the usual permissions (0666 less the umask), not the temporary file's 0600. Only a
    regular file (or a new one) is replaced: a device, FIFO or other special file at ``path``
    is refused (a rename would replace ``/dev/null`` itself when run as root). A failed write
    (disk full, permission) is an ``OSError`` naming ``path``, not the temporary file."""
    p = Path(path)
    _check_regular(p, "output")
    try:
        fd, tmp = tempfile.mkstemp(dir=p.parent if str(p.parent) else ".", prefix=f".{p.name}.",
                                   suffix=suffix)
    except OSError as e:
        raise OSError(e.errno, f"cannot write {str(p)!r}: {e.strerror}") from None
    os.close(fd)
    try:
        try:
            yield tmp
            with open(tmp, "rb") as f:
                os.fsync(f.fileno())
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o666 & ~umask)
            os.replace(tmp, p)
        except OSError as e:
            if e.filename is None and "cannot write" in str(e):
                raise
            raise OSError(e.errno, f"cannot write {str(p)!r}: {e.strerror or e}") from None
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise

def _check_regular(path: Path, what: str) -> None:
    if path.exists() and not path.is_file():
        kind = "a directory" if path.is_dir() else "a special file (device, FIFO or socket)"
        raise ParameterError(f"{what} = {str(path)!r}: is {kind}; outputs are written to "
                             "regular files only")

FIGURE_SUFFIXES = (".png", ".pdf", ".svg")
"""The figure formats the command line writes (by the file's extension)."""

def check_output(path: str | os.PathLike | None, what: str,
                 suffixes: tuple[str, ...] | None = None) -> None:
    """Fail before any work if ``path`` (an output file; ``None`` or ``"-"``: none) could not be
    written: its directory does not exist or cannot be written, it is a directory or a special
    file, or (with ``suffixes``, e.g. :data:`FIGURE_SUFFIXES`) its extension is none of them."""
    if path is None or str(path) == "-":
        return
    p = Path(path)
    if suffixes is not None and p.suffix.lower() not in suffixes:
        raise ParameterError(f"{what} = {str(path)!r}: must end in one of {list(suffixes)}")
    parent = p.resolve().parent
    if not parent.is_dir():
        raise ParameterError(f"{what} = {str(path)!r}: directory {str(parent)!r} does not exist")
    _check_regular(p, what)
    try:  # the directory must take a new file (the temporary one of atomic_output)
        fd, probe = tempfile.mkstemp(dir=parent, prefix=f".{p.name}.", suffix=".probe")
    except OSError as e:
        raise OSError(e.errno, f"{what} = {str(path)!r}: cannot write in {str(parent)!r}: "
                      f"{e.strerror}") from None
    os.close(fd)
    os.unlink(probe)

def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` atomically (:func:`atomic_output`)."""
    with atomic_output(path) as tmp, open(tmp, "w", encoding="utf-8", newline="") as f:
        f.write(text)

def check_keys(data: dict[str, Any], where: str, allowed, required=()) -> None:
    """Reject a key of ``data`` outside ``allowed`` and a missing ``required`` one, naming
    ``where`` (a file or table) and the key; ``data`` that is not a table is refused too."""
    if not isinstance(data, dict):
        raise ParameterError(f"{where}: expected a table, got {type(data).__name__} {data!r}")
    unknown = sorted(set(data) - set(allowed))
    if unknown:
        raise ParameterError(f"{where}: unknown key {unknown[0]!r}; allowed: {sorted(allowed)}")
    missing = sorted(set(required) - set(data))
    if missing:
        raise ParameterError(f"{where}: missing key {missing[0]!r}")
