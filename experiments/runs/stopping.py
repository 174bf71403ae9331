"""Stopping a run on SIGINT (Ctrl-C) or SIGTERM (SLURM, ``timeout``) between whole steps.

Inside :class:`StopSignals` the two signals only set a flag; the run loop asks
:meth:`StopSignals.requested` after every whole step, so the state that is written
and checkpointed is the state after a complete step (a ``KeyboardInterrupt`` raised
in the middle of a step would leave half-updated arrays).  A second signal of
either kind while the flag is set stops at once, the old way.  Outside the main
thread (dask workers) signals cannot be handled and nothing is installed.

After writing what it recorded, the run raises :class:`RunInterrupted`; the command
line exits with 128 + the signal number (130 for SIGINT, 143 for SIGTERM).
"""

from __future__ import annotations

import signal
import threading

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class RunInterrupted(Exception):
    """A run stopped on a signal after writing what it recorded."""

    def __init__(self, signum: int, stop_reason: str, out=None, checkpoint=None):
        self.signum = signum
        self.stop_reason = stop_reason
        self.out = out
        self.checkpoint = checkpoint
        text = f"{stop_reason}; partial output {out}"
        if checkpoint is not None:
            text += f", checkpoint {checkpoint} (continue with --resume)"
        super().__init__(text)

    @property
    def exit_code(self) -> int:
        return 128 + int(self.signum)


def signal_name(signum: int) -> str:
    return "Ctrl-C, SIGINT" if signum == signal.SIGINT else signal.Signals(signum).name


class StopSignals:
    """Context manager: SIGINT and SIGTERM set :attr:`signum` instead of stopping."""

    def __init__(self):
        self.signum = None
        self._previous = {}

    def requested(self) -> bool:
        return self.signum is not None

    def _handle(self, signum, frame):
        if self.signum is not None:  # a second signal: stop now
            self._restore()
            raise KeyboardInterrupt
        self.signum = signum

    def _restore(self):
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        self._previous.clear()

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            for sig in SIGNALS:
                self._previous[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc):
        self._restore()
        return False
