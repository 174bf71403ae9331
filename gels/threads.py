"""How many threads the compiled kernels use for a piece of work.

numba's parallel loops pay a launch and barrier cost on every call: a few
microseconds on an idle machine, and hundreds when another process holds the other
core (measured: 400 us against 1.7 us on one thread for a 216-element kernel while
the second core was busy).  Small gels, small grids and many small gels in a world
therefore run their kernels on one thread; only work above the thresholds below
uses all of numba's threads.  A world's run, whose gels go through one batched
kernel call per part, instead times its steps on one thread and on all threads and
keeps the faster (:class:`chemotaxis.batch.threads.ThreadChooser`, next to those
kernels).  The kernels give bitwise the same results on any number of threads
(tested), so this changes speed only.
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
