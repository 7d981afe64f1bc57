"""Ctrl-C where imports catch it: trimesh's optional imports catch
BaseException, so a KeyboardInterrupt landing in one of them is kept as a
placeholder module and lost, and the command runs on. Imports that may
reach them run with SIGINT and SIGTERM held back, which are then taken as
they would have been, once the import is done."""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager


@contextmanager
def signals_held():
    """SIGINT and SIGTERM held back meanwhile (in the main thread; elsewhere
    signals are not delivered to Python anyway)."""
    if not hasattr(signal, "pthread_sigmask") or threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def import_trimesh():
    """The trimesh module, imported with signals held the first time."""
    with signals_held():
        import trimesh
    return trimesh
