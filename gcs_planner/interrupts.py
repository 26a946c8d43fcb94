"""Interrupts that always stop the run: Ctrl-C inside FCL callbacks, SIGTERM, batch workers.

python-fcl calls our collision callback from C++ through Cython; a KeyboardInterrupt
raised there is printed as "Exception ignored in: 'fcl.fcl.CollisionCallBack'" and
swallowed, and the run went on for 35-43 s and replaced the output folder. The CLI
installs :func:`install`: the handler counts the signal before raising, and the scene
compares the count before and after every FCL call: if it moved and we are still
running, the interrupt was swallowed inside the call, and :func:`check` raises it again.
SIGTERM and SIGHUP are turned into the same interrupt, so ``finally`` blocks (staging
folders, the lock file, the vehicle's RTL) run for them too.
"""

from __future__ import annotations

import ctypes
import os
import signal
from typing import Any

#: signals received so far (read before and after every FCL call)
received = 0
_last = 0  #: the number of the last one
_HANDLED = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class Interrupted(KeyboardInterrupt):
    """A signal that stops the run (a KeyboardInterrupt, so Ctrl-C handling applies)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def _handler(signum: int, frame: Any) -> None:
    global received, _last
    received += 1
    _last = signum
    raise Interrupted(signum)


def install() -> None:
    """Make SIGINT, SIGTERM and SIGHUP raise :class:`Interrupted` (main thread only)."""
    for sig in _HANDLED:
        if sig == signal.SIGHUP or signal.getsignal(sig) is not signal.SIG_IGN:
            signal.signal(sig, _handler)


def check(before: int) -> None:
    """After a C call that began when ``received`` was ``before``: re-raise a swallowed one."""
    if received != before:
        raise Interrupted(_last or signal.SIGINT)


def die_with_parent(parent: int) -> None:
    """In a worker process: get SIGKILL when the parent dies (Linux), ignore Ctrl-C.

    The terminal's Ctrl-C reaches the whole process group; the parent alone decides and
    kills the workers, so they print nothing and never outlive it. ``parent`` is the
    parent's pid (passed by the pool's initializer).
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        pr_set_pdeathsig = 1
        libc.prctl(pr_set_pdeathsig, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):  # not Linux: workers end when their pipe closes
        return
    if os.getppid() != parent:  # the parent died before prctl: nobody would send it
        os._exit(1)
