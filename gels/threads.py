"""How many threads the compiled kernels use for a piece of work.

numba's parallel loops pay a launch and barrier cost on every call: a few
microseconds on an idle machine, and hundreds when another process holds the other
core (measured: 400 us against 1.7 us on one thread for a 216-element kernel while
the second core was busy).  Small gels, small grids and many small gels in a world
therefore run their kernels on one thread; only work above the thresholds below
uses all of numba's threads.  A world's run, whose gels go through one batched
kernel call per part (:mod:`chemotaxis.batch`), instead lets a :class:`ThreadChooser`
time its steps on one thread and on all threads and keep the faster: two threads pay
on an idle machine, one thread when the other core is busy.  The kernels give bitwise
the same results on any number of threads (tested), so this changes speed only.
"""

from __future__ import annotations

import contextlib

import numba

#: Elements of one gel (or cells of one grid) below which kernels run on one thread.
PARALLEL_MIN_ELEMENTS = 20_000
PARALLEL_MIN_CELLS = 400_000


_outer_threads = []  # the thread count the user had when the outermost block began


@contextlib.contextmanager
def threads_for(n_items, threshold=PARALLEL_MIN_ELEMENTS):
    """Run the block on one numba thread when ``n_items < threshold``.

    Otherwise on the thread count that was in force when the outermost such block
    began (so a block for a large grid inside a block for small gels gets the
    user's threads back, and a user's or worker's ``set_num_threads(1)`` holds).
    """
    previous = numba.get_num_threads()
    if not _outer_threads:
        _outer_threads.append(previous)
        outermost = True
    else:
        outermost = False
    wanted = _outer_threads[0] if n_items >= threshold else 1
    if wanted != previous:  # setting costs a few microseconds even when nothing changes
        numba.set_num_threads(wanted)
    try:
        yield
    finally:
        if numba.get_num_threads() != previous:
            numba.set_num_threads(previous)
        if outermost:
            _outer_threads.clear()


def outer_threads() -> int:
    """The thread count in force when the outermost :func:`threads_for` block began
    (numba's current count outside any block)."""
    return _outer_threads[0] if _outer_threads else numba.get_num_threads()


class ThreadChooser:
    """Choose, by timing, between one thread and ``most`` threads for a repeated step.

    Whether a parallel launch pays depends on the work and on the machine's load: on an
    idle 2-core machine the batched world step of four small gels runs about 1.5 times
    faster on two threads, while a busy second core makes parallel launches wait for it
    now and then (single steps of 5 to 80 ms, measured with a busy loop on the other
    core: the mean, not the median, is what a run pays).  So the steps are timed: at
    the start of a period ``probe`` steps run on one thread and ``probe`` on ``most``;
    the rest of the period uses the count with the smaller mean step time.  On ``most``
    threads every ``window`` steps are compared again with the one-thread mean, and a
    window slower than it (times ``margin``) switches to one thread for the rest of the
    period.  Each probe that one thread wins doubles the next period (up to
    ``max_period``), so a loaded machine pays for few probes; a win of ``most`` resets
    it.  The kernels give bitwise the same results on any thread count (tested), so this
    changes speed only.
    """

    def __init__(self, most, probe=8, period=400, max_period=6400, window=50, margin=1.1):
        self.most = int(most)
        self.probe = int(probe)
        self.base_period = self.period = int(period)
        self.max_period = int(max_period)
        self.window = int(window)
        self.margin = float(margin)
        self.choice = 1
        self._k = 0
        self._one = []
        self._most = []
        self._one_mean = float("inf")
        self._window = []

    def threads(self) -> int:
        """The thread count for the next step."""
        if self.most <= 1:
            return 1
        k = self._k
        if k < self.probe:
            return 1
        if k < 2 * self.probe:
            return self.most
        return self.choice

    def record(self, seconds, usable=True) -> None:
        """The wall time of the step just run on :meth:`threads` threads; ``usable``
        false for a step with extra work (a limit estimate): it is not compared."""
        if self.most <= 1:
            return
        k = self._k
        n = self.threads()
        self._k = k + 1
        if k < 2 * self.probe:
            if usable:
                (self._one if k < self.probe else self._most).append(seconds)
            if self._k == 2 * self.probe:
                self._one_mean = _mean(self._one)
                most_wins = _mean(self._most) < self._one_mean
                self.choice = self.most if most_wins else 1
                self.period = (self.base_period if most_wins
                               else min(2 * self.period, self.max_period))
                self._window = []
        elif n == self.most and usable:
            self._window.append(seconds)
            if len(self._window) == self.window:
                if _mean(self._window) > self.margin * self._one_mean:
                    self.choice = 1  # slower than one thread now: the rest of the period
                self._window = []
        if self._k >= self.period:
            self._k = 0
            self._one = []
            self._most = []


def _mean(values):
    return sum(values) / len(values) if values else float("inf")
