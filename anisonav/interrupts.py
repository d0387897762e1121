"""Interrupts: SIGINT, SIGTERM and SIGHUP end a command cleanly, with exit code 128 + signal.

Under :func:`interrupts_raised` each of the three signals removes the live temporary files
(:func:`anisonav.io.atomic.remove_temporaries`) and raises :class:`Interrupted`, a
:class:`KeyboardInterrupt` carrying the signal, so that every ``finally`` and context manager
unwinds (temporary outputs discarded, destinations untouched).  The command line turns it into
``anisonav: interrupted (SIGTERM)`` and exit 130 (SIGINT), 143 (SIGTERM) or 129 (SIGHUP), the
codes a shell gives a process killed by these signals.

Python runs signal handlers between bytecodes: a signal that arrives while a compiled search
kernel (anisonav._engine) runs takes effect when the kernel returns.
"""
from __future__ import annotations

import contextlib
import signal
import threading

__all__ = ["Interrupted", "HANDLED", "interrupts_raised", "signals_held"]

#: The signals that end a command cleanly (those that exist on this platform).
HANDLED = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP")
                if hasattr(signal, name))


class Interrupted(KeyboardInterrupt):
    """A command was interrupted by ``signum``; ``exit_code`` is ``128 + signum``."""

    def __init__(self, signum: int = signal.SIGINT):
        self.signum = int(signum)
        super().__init__(self.name)

    @property
    def name(self) -> str:
        try:
            return signal.Signals(self.signum).name
        except ValueError:
            return f"signal {self.signum}"

    @property
    def exit_code(self) -> int:
        return 128 + self.signum


def _raise(signum, frame):
    from .io.atomic import remove_temporaries

    remove_temporaries()
    raise Interrupted(signum)


def _main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


@contextlib.contextmanager
def interrupts_raised(signals=HANDLED):
    """Within the block, ``signals`` raise :class:`Interrupted` (main thread only; a no-op
    elsewhere, as Python delivers signals to the main thread).  The previous handlers are
    restored afterwards.  A signal that was ignored when the block began (``nohup``) stays
    ignored."""
    if not _main_thread():
        yield
        return
    previous = {}
    try:
        for signum in signals:
            old = signal.getsignal(signum)
            if old is signal.SIG_IGN:
                continue
            previous[signum] = old
            signal.signal(signum, _raise)
        yield
    finally:
        for signum, old in previous.items():
            signal.signal(signum, old)


@contextlib.contextmanager
def signals_held(signals=HANDLED):
    """Hold ``signals`` back during the block (main thread, POSIX): they are delivered when it
    ends, so an interrupt cannot fall between two steps that must happen together (the renames
    of a command's outputs)."""
    usable = hasattr(signal, "pthread_sigmask") and _main_thread()
    if not usable:
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, set(signals))
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)
