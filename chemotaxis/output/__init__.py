"""What a run writes: its record, snapshots, frames and surface gaps, the dataset and its
checkpoints (docs/guide/output.md, docs/guide/checkpoints.md).

* :mod:`chemotaxis.output.recording`: :class:`~chemotaxis.output.recording.RunRecorder`,
  one dataset layout for a lone gel or a world;
* :mod:`chemotaxis.output.snapshots`, :mod:`chemotaxis.output.frames`: full-field
  snapshots and movie frames;
* :mod:`chemotaxis.output.surface_gap`: the gap between the surfaces of two gels;
* :mod:`chemotaxis.output.writer`: CF-style attributes and atomic netCDF files;
* :mod:`chemotaxis.output.checkpoint`: the full state of a run, to continue it exactly.

The names of the module ``chemotaxis.output`` (the writer) before issue 41 import from
here.
"""

from chemotaxis.output.writer import (FAIL_WRITE_VARIABLE, atomic_target, dimensionless,
                                      package_version, scaled, standard_attributes,
                                      write_dataset)

__all__ = ["FAIL_WRITE_VARIABLE", "package_version", "standard_attributes", "scaled",
           "dimensionless", "atomic_target", "write_dataset"]
