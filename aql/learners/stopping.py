"""Ctrl-C and SIGTERM during a compiled run: stopped within an episode, never a traceback.

Python runs a signal's handler in the main thread between bytecodes, so during one long call
into compiled code a signal waits for the call to end, and a handler that raises while numba
boxes the result gives ``SystemError: ... returned a result with an exception set``.
:func:`call_stoppable` therefore runs the compiled loop (which holds no GIL) in a helper thread
while the main thread waits, where a signal's handler runs within a tenth of a second. When the handler raises
(KeyboardInterrupt, or the commands' SIGTERM exception), the loop is told to stop through its
``stop`` flag, read between episodes; the main thread waits for it to return (a few
milliseconds), discards the unfinished run, and raises the same exception.

A handler's exception can still be swallowed where it is raised (numpy, for one, turns an
exception inside a comparison of its scalars into a plain False), so the commands' handlers also
record the signal (:func:`record_signal`); :func:`raise_if_signalled` raises it again at the next
checkpoint (before each run, between tasks, before a table is written), so no signal is lost.

Where no signal can raise (a worker process, which leaves Ctrl-C to its parent, or a thread
other than the main one, which never runs handlers) the loop is called directly, in this
thread, at no cost.
"""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager


_RECEIVED: list[BaseException] = []  # the exception of each signal a handler raised, unhandled


def record_signal(exception: BaseException) -> BaseException:
    """Note that a signal's handler raises ``exception`` (see :func:`raise_if_signalled`)."""
    _RECEIVED.append(exception)
    return exception


def raise_if_signalled() -> None:
    """Raise again the first recorded signal's exception, if one was recorded and not yet
    handled (:func:`signal_handled`)."""
    if _RECEIVED:
        raise _RECEIVED[0]


def signal_handled() -> None:
    """The command has reported its signal: forget what was recorded."""
    _RECEIVED.clear()


def signals_can_raise() -> bool:
    """Whether a signal's Python handler may raise in this thread: the main thread, with a
    handler (Python's, or the commands') for SIGINT or SIGTERM."""
    if threading.current_thread() is not threading.main_thread():
        return False
    handlers = (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM))
    return any(callable(handler) for handler in handlers)


def call_stoppable(kernel, *args):
    """``kernel(*args, stop)``: ``stop`` a fresh flag (a one-element int8 array, 0), set to 1 if a
    signal's handler raises while the kernel runs; then that exception, once the kernel has
    returned."""
    import numpy as np  # here: the commands import this module before numpy, for their handlers

    raise_if_signalled()
    stop = np.zeros(1, dtype=np.int8)
    if not signals_can_raise():
        return kernel(*args, stop)
    future = _helper().submit(kernel, *args, stop)
    try:
        return _wait(future)
    except BaseException:
        stop[0] = 1
        _wait_quietly(future)
        raise


_HELPER = {}  # process id -> the one helper thread's executor of that process, made on first use


def _helper():
    """The helper thread's executor (one thread, for the life of the process: handing a run to
    it costs about 40 us, starting a thread per run several times that). Its thread blocks
    SIGINT and SIGTERM, so that the kernel delivers them to the main thread, which runs their
    handlers. A process forked from one that had it makes its own (a fork copies no thread)."""
    import os

    pid = os.getpid()
    if pid not in _HELPER:
        from concurrent.futures import ThreadPoolExecutor

        def block_signals():
            signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})

        _HELPER.clear()  # a parent's, whose thread is not in this process
        _HELPER[pid] = ThreadPoolExecutor(1, thread_name_prefix="aql-compiled-run",
                                          initializer=block_signals)
    return _HELPER[pid]


def _wait(future, poll: float = 0.1):
    """The future's result; the main thread wakes every ``poll`` seconds meanwhile, so that a
    signal's handler runs within that time whichever thread the signal reached."""
    from concurrent.futures import TimeoutError as Pending

    while True:
        try:
            return future.result(timeout=poll)
        except Pending:
            continue


def _wait_quietly(future) -> None:
    """Wait for the stopped kernel to return; a second signal meanwhile is the same stop (its
    exception is not raised twice)."""
    while not future.done():
        try:
            future.exception(timeout=0.1)
        except BaseException:  # noqa: BLE001 - already stopping; a timeout: wait on
            pass


@contextmanager
def deferred_signals():
    """Hold SIGINT and SIGTERM back while the block runs (renaming a finished table into place
    and writing its sidecar, say), then let them through: a signal meanwhile is taken once the
    block is done, so the block is never cut between its steps. In the main thread only (signals
    are delivered there); elsewhere the block runs as it is."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    held = {signal.SIGINT, signal.SIGTERM}
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, held)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)
