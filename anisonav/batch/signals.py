"""Signals held back or ignored while a finished job is recorded or a worker process starts."""
from __future__ import annotations

import contextlib
import signal
import threading


@contextlib.contextmanager
def signals_deferred():
    """Hold SIGINT and SIGTERM back (main thread, POSIX) while a finished job is recorded, so
    that an interrupt cannot fall between its outputs, its marker and its report line."""
    usable = (hasattr(signal, "pthread_sigmask")
              and threading.current_thread() is threading.main_thread())
    if not usable:
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


@contextlib.contextmanager
def sigint_ignored():
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)
