"""How many threads a world's batched kernels use: one or all, chosen by timing.

The gels of a world go through one batched kernel call per part (:mod:`chemotaxis.batch`),
whose parallel loops pay a launch and barrier cost on every call (:mod:`gels.threads`:
a few microseconds on an idle machine, hundreds when another process holds the other
core).  So a world's run lets a :class:`ThreadChooser` time its steps on one thread and
on all threads and keep the faster: two threads pay on an idle machine, one thread when
the other core is busy.  The kernels give bitwise the same results on any number of
threads (tested), so this changes speed only.
"""

from __future__ import annotations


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
