"""Interrupts that always stop the run: Ctrl-C inside FCL callbacks, SIGTERM, batch workers.

python-fcl calls our collision callback from C++ through Cython; a KeyboardInterrupt
raised there is printed as "Exception ignored in: 'fcl.fcl.CollisionCallBack'" and
swallowed, and the run went on for 35-43 s and replaced the output folder. The CLI
installs :func:`install`: the handler remembers the signal before raising, and the
scene's query loops call :func:`check` after every FCL call, which raises it again.
SIGTERM and SIGHUP are turned into the same interrupt, so ``finally`` blocks (staging
folders, the lock file, the vehicle's RTL) run for them too.
"""

from __future__ import annotations

import ctypes
import os
import signal
from typing import Any

#: the signal number received and not yet handled, else 0 (read on the hot path)
pending = 0
_HANDLED = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class Interrupted(KeyboardInterrupt):
    """A signal that stops the run (a KeyboardInterrupt, so Ctrl-C handling applies)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def _handler(signum: int, frame: Any) -> None:
    global pending
    pending = signum
    raise Interrupted(signum)


def install() -> None:
    """Make SIGINT, SIGTERM and SIGHUP raise :class:`Interrupted` (main thread only)."""
    for sig in _HANDLED:
        if sig == signal.SIGHUP or signal.getsignal(sig) is not signal.SIG_IGN:
            signal.signal(sig, _handler)


def check() -> None:
    """Raise the interrupt a C callback swallowed (cheap: one global read)."""
    if pending:
        raise Interrupted(pending)


def clear() -> None:
    """Forget a handled interrupt (the CLI's top level, tests)."""
    global pending
    pending = 0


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
