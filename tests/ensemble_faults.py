"""Worker faults for the ensemble tests, passed to ``run_ensemble(replica_setup=...)``.

Each fault is a small picklable object: the runner calls it with the seed in the worker
process just before that replica starts, and for its own seed it patches the production
module so that the worker process dies as a node failure or an out-of-memory kill would.
The patch lives only in that worker and dies with it.  The workers import this module by
name (a spawned worker gets the test process's ``sys.path``, which holds ``tests/``).
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class _Fault:
    """A fault that strikes the replica for ``seed`` and no other."""

    seed: int

    def __call__(self, seed: int) -> None:
        if seed == self.seed:
            self.install()

    def install(self) -> None:
        raise NotImplementedError


class DieWhileWriting(_Fault):
    """The replica leaves a half-written temporary file and exits."""

    def install(self) -> None:
        import experiments.runs.common as run_common

        def dying_writer(ds, path, groups=None, **options):
            path = Path(path)
            fd, _tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp",
                                        dir=path.parent)
            os.write(fd, b"\x89HDF\r\n\x1a\n half a file")
            os._exit(1)

        run_common.write_dataset = dying_writer  # the one writer of lone gels and worlds


class DieAfterCheckpoint(_Fault):
    """The replica exits right after its first checkpoint is saved."""

    def install(self) -> None:
        import chemotaxis.output.checkpoint as checkpoint_module

        save = checkpoint_module.save_checkpoint

        def save_then_die(*args, **kwargs):
            save(*args, **kwargs)
            os._exit(1)

        checkpoint_module.save_checkpoint = save_then_die
