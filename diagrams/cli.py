"""What every ``vls-*`` program shares at its command line: one-line errors and interrupts.

- :class:`OneLineArgumentParser`: argparse that reports a bad argument as one
  ``error: ...`` line and exit status 2 (argparse prints a usage block).
- :func:`exit_on_interrupt`: wraps a program's ``main`` so that Ctrl-C
  (SIGINT) or SIGTERM ends it with one line and exit status 130, without a
  traceback; the program's output folder (diagrams/output.py) is then left
  as it was, the temporary folder removed.
- :func:`quiet_drake_notices`: drops Drake's notices that concern nothing in
  this project (today one: the ground half space and deformable contact,
  while no model here is deformable), so that a run prints only its own news.
- :class:`StopRequests`: for a program that can stop early and keep what it
  computed (vls-walk): while active, SIGINT and SIGTERM only set a flag that
  the program polls (``stop()``, or ``stop.requested``) between steps; a
  second signal raises KeyboardInterrupt, for a user who insists.

Exit statuses: 0 success, 1 the computation failed (partial results kept
where the program says so), 2 bad input (nothing done), 130 interrupted.
"""

from __future__ import annotations

import argparse
import functools
import logging
import signal
import sys
import threading

__all__ = ["OneLineArgumentParser", "StopRequests", "exit_on_interrupt", "quiet_drake_notices",
           "INTERRUPTED_EXIT_STATUS"]

# Beginnings of Drake log messages that say nothing about this project's runs.
IRRELEVANT_DRAKE_NOTICES = (
    # Logged once when the ground (a HalfSpace with contact properties) is
    # registered: half spaces take no part in *deformable* contact, and no
    # body of this project is deformable.
    "Rigid (non-deformable) half spaces are not currently supported for deformable contact",
)

# Exit status of a run stopped by SIGINT or SIGTERM (128 + SIGINT, the shell's convention for Ctrl-C).
INTERRUPTED_EXIT_STATUS = 130


class OneLineArgumentParser(argparse.ArgumentParser):
    """argparse that reports bad arguments as one ``error: ...`` line, exit 2."""

    def error(self, message):
        sys.stderr.write(f"error: {message}\n")
        raise SystemExit(2)


class _DropIrrelevantDrakeNotices(logging.Filter):
    def filter(self, record: logging.LogRecord) -> bool:
        return not str(record.getMessage()).startswith(IRRELEVANT_DRAKE_NOTICES)


def quiet_drake_notices() -> None:
    """Filters IRRELEVANT_DRAKE_NOTICES out of the "drake" logger (idempotent)."""
    logger = logging.getLogger("drake")
    if not any(isinstance(f, _DropIrrelevantDrakeNotices) for f in logger.filters):
        logger.addFilter(_DropIrrelevantDrakeNotices())


def _signal_name(signum: int) -> str:
    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


class StopRequests:
    """A context manager that turns SIGINT and SIGTERM into a stop request.

    Use::

        with StopRequests() as stop:
            while not done and not stop():
                advance a little

    ``stop()`` (or ``stop.requested``) is True after the first signal;
    ``stop.signal_name`` says which ("SIGINT", "SIGTERM"). A second signal
    raises KeyboardInterrupt. Outside the main thread (where Python cannot
    install handlers) it does nothing and never requests a stop.

    ``StopRequests(interrupt_at_once=True)`` raises KeyboardInterrupt at the
    first signal too (for a program blocked in a wait, such as vls-sweep),
    and still records it: Python loses an exception raised by a signal
    handler when the signal lands while a garbage-collector callback or a
    ``__del__`` runs (it prints "Exception ignored in ..." and goes on;
    Dask's ``GCDiagnosis`` callback is one, seen in CI). Such a program calls
    ``raise_if_requested()`` at its next safe point, so a lost interrupt
    ends it there instead of never.
    """

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self, *, interrupt_at_once: bool = False):
        self.requested = False
        self.signal_name = ""
        self._interrupt_at_once = interrupt_at_once
        self._previous = {}

    def __call__(self) -> bool:
        return self.requested

    def raise_if_requested(self) -> None:
        """KeyboardInterrupt if a signal has come (one a handler's exception may have lost)."""
        if self.requested:
            raise KeyboardInterrupt

    def _handle(self, signum, frame):
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True
        self.signal_name = _signal_name(signum)
        if self._interrupt_at_once:
            raise KeyboardInterrupt

    def __enter__(self) -> "StopRequests":
        if threading.current_thread() is threading.main_thread():
            for signum in self.SIGNALS:
                self._previous[signum] = signal.signal(signum, self._handle)
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
        self._previous.clear()


def _raise_keyboard_interrupt(signum, frame):
    raise KeyboardInterrupt


def exit_on_interrupt(main):
    """Decorates a ``main(argv) -> int``: SIGINT or SIGTERM -> one line on stderr, exit 130.

    SIGTERM is handled like Ctrl-C (KeyboardInterrupt) while ``main`` runs,
    so that ``with`` blocks clean up (the temporary output folder is
    removed) instead of the process dying where it stands.
    """

    @functools.wraps(main)
    def wrapper(*args, **kwargs):
        previous = None
        in_main_thread = threading.current_thread() is threading.main_thread()
        if in_main_thread:
            previous = signal.signal(signal.SIGTERM, _raise_keyboard_interrupt)
        try:
            return main(*args, **kwargs)
        except KeyboardInterrupt:
            sys.stderr.write("error: interrupted; no output written\n")
            return INTERRUPTED_EXIT_STATUS
        finally:
            if in_main_thread:
                signal.signal(signal.SIGTERM, previous)

    return wrapper
