"""Interrupts that always stop the run: Ctrl-C inside FCL callbacks, SIGTERM, batch workers.

python-fcl calls our collision callback from C++ through Cython; a KeyboardInterrupt
raised there is printed as "Exception ignored in: 'fcl.fcl.CollisionCallBack'" and
swallowed, and the run went on for 35-43 s and replaced the output folder. The CLI
installs :func:`install`: the handler counts the signal before raising, and the scene
compares the count before and after every FCL call: if it moved and we are still
running, the interrupt was swallowed inside the call, and :func:`check` raises it again.
SIGTERM and SIGHUP are turned into the same interrupt, so ``finally`` blocks (staging
folders, the lock file, the vehicle's RTL) run for them too.

:class:`held` defers them over a few system calls that must not be cut (a staging folder
made and remembered, two renames). Blocking them with ``pthread_sigmask`` alone did not:
the mask is the main thread's, the kernel hands a process-directed SIGTERM to any thread
that does not block it (numpy's OpenBLAS threads), and CPython then runs the handler in
the main thread at its next bytecode, inside the block. A SIGTERM landing in
``tempfile.mkdtemp`` left the empty staging folder behind, 1 in 25 re-plans on a loaded
machine. The handler itself now waits while a hold is on.
"""

from __future__ import annotations

import ctypes
import os
import signal
from types import TracebackType
from typing import Any

#: signals received so far (read before and after every FCL call)
received = 0
_last = 0  #: the number of the last one
_HANDLED = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
_holds = 0  #: :class:`held` blocks open (nested)
_deferred: int | None = None  #: a signal that came during a hold, raised when it ends


class Interrupted(KeyboardInterrupt):
    """A signal that stops the run (a KeyboardInterrupt, so Ctrl-C handling applies)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def _handler(signum: int, frame: Any) -> None:
    global received, _last, _deferred
    received += 1
    _last = signum
    if _holds:
        _deferred = signum
        return
    raise Interrupted(signum)


class held:
    """Defer SIGINT, SIGTERM and SIGHUP for the few statements of a ``with`` block.

    A signal that comes meanwhile is raised as :class:`Interrupted` when the outermost
    hold ends (after the block's own exception, if any, which it then replaces), or, with
    ``reraise=False``, only recorded in :attr:`signum`. Without :func:`install`'s handler
    (a library caller), the main thread's ``pthread_sigmask`` is all there is.

    Parameters
    ----------
    reraise
        Raise the deferred signal at the end (default), or leave it in :attr:`signum`.
    """

    def __init__(self, reraise: bool = True) -> None:
        self.reraise = reraise
        self.signum: int | None = None  #: the signal deferred by this (outermost) hold
        self._mask: set[signal.Signals] | None = None

    def __enter__(self) -> held:
        global _holds
        _holds += 1
        try:
            self._mask = signal.pthread_sigmask(signal.SIG_BLOCK, _HANDLED)
        except (AttributeError, ValueError, OSError):  # no pthread_sigmask here
            self._mask = None
        return self

    def __exit__(self, typ: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        global _holds, _deferred
        try:
            if self._mask is not None:  # one pending in this thread runs _handler now
                signal.pthread_sigmask(signal.SIG_SETMASK, self._mask)
        finally:
            _holds -= 1
        if _holds == 0 and _deferred is not None:
            self.signum, _deferred = _deferred, None
            if self.reraise:
                raise Interrupted(self.signum)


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
