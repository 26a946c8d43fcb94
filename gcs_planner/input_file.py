"""Reading input files a hostile but fair user may hand us: regular files, size-capped.

A FIFO blocks ``open()``/``read()`` forever, ``/dev/zero`` (or a symlink to it) never
ends, and a 50 MB YAML file takes minutes to parse: every input file (site, scenario,
batch, mission, mesh) is checked here first. The file is opened non-blocking and checked
again on the open descriptor, so a path swapped for a FIFO between the checks cannot
hang us either.
"""

from __future__ import annotations

import math
import os
import stat
from typing import Callable

from gcs_planner.errors import ConfigError

#: default cap on any input file (MB); ``--max-input-mb`` or GCS_PLANNER_MAX_INPUT_MB
DEFAULT_MAX_INPUT_MB = 20.0
_ENV = "GCS_PLANNER_MAX_INPUT_MB"
_cap_mb: float | None = None


def set_max_input_mb(mb: float | None) -> None:
    """Set the cap for this process (None: back to the environment / default)."""
    global _cap_mb
    _cap_mb = mb


def max_input_bytes() -> int:
    """The cap in bytes in force now."""
    mb = _cap_mb
    if mb is None:
        raw = os.environ.get(_ENV, "").strip()
        if not raw:
            return int(DEFAULT_MAX_INPUT_MB * 1024 * 1024)
        try:
            mb = float(raw)
        except ValueError:
            mb = math.nan
        if not (math.isfinite(mb) and mb >= 0.001):  # 'abc' was the default, silently
            raise ConfigError(None, f"${_ENV}", f"expected a number of MB >= 0.001, got {raw!r}")
    return int(mb * 1024 * 1024)


def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "not a regular file"


def check_input_file(path: str | os.PathLike[str], fail: Callable[[str], Exception]) -> int:
    """The file's size; raise ``fail(reason)`` unless it is a regular file under the cap."""
    try:
        st = os.stat(path)  # follows symlinks: a link to /dev/zero is a device
    except FileNotFoundError:
        raise fail("file not found") from None
    except OSError as exc:
        raise fail(f"cannot read: {exc.strerror or exc}") from None
    return _check_stat(st, fail)


def _check_stat(st: os.stat_result, fail: Callable[[str], Exception]) -> int:
    if not stat.S_ISREG(st.st_mode):
        raise fail(f"is {_kind(st.st_mode)}, expected a regular file")
    cap = max_input_bytes()
    if st.st_size > cap:
        raise fail(f"file is {st.st_size / 1e6:.1f} MB, over the {cap / 1024 / 1024:g} MB input cap "
                   "(raise it with --max-input-mb)")
    return st.st_size


def read_input_bytes(path: str | os.PathLike[str], fail: Callable[[str], Exception]) -> bytes:
    """Read a regular file of at most the cap; ``fail(reason)`` for anything else."""
    check_input_file(path, fail)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise fail(f"cannot read: {exc.strerror or exc}") from None
    with os.fdopen(fd, "rb") as f:
        _check_stat(os.fstat(fd), fail)  # the path may have changed since the stat
        data = f.read(max_input_bytes() + 1)
    if len(data) > max_input_bytes():  # grew while we read
        _check_stat(os.stat_result((stat.S_IFREG, 0, 0, 0, 0, 0, len(data), 0, 0, 0)), fail)
    return data


def read_input_text(path: str | os.PathLike[str], fail: Callable[[str], Exception]) -> str:
    """:func:`read_input_bytes` decoded as UTF-8 (a BOM is accepted)."""
    data = read_input_bytes(path, fail)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise fail(f"not UTF-8 text ({exc.reason} at byte {exc.start})") from None

