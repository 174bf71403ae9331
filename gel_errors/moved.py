"""Old module names that still import, as the modules that hold them now: the same object,
whatever else is installed (the bottom layer, so every package that moved modules into
folders answers its old names the same way: :data:`experiments.MOVED`,
:data:`chemotaxis.MOVED`).

:func:`answer_old_names` puts a :class:`MovedModules` for a table ``{old name: new name}``
first on ``sys.meta_path``, so that no other copy of the package (an editable install of
another work tree) answers an old name with an old file; it answers nothing else.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys


class MovedModules(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Imports an old module name of ``table`` as the module that holds it now (the same
    object)."""

    def __init__(self, table: dict[str, str]):
        self.table = table
        self._specs = {}

    def find_spec(self, name, path=None, target=None):
        return importlib.util.spec_from_loader(name, self) if name in self.table else None

    def create_module(self, spec):
        module = importlib.import_module(self.table[spec.name])
        self._specs[spec.name] = module.__spec__  # the import machinery sets the old name's
        return module

    def exec_module(self, module):
        module.__spec__ = self._specs.pop(module.__spec__.name)


def answer_old_names(table: dict[str, str]) -> None:
    """Answer the old names of ``table`` from now on (once, however often it is called)."""
    if not any(isinstance(finder, MovedModules) and finder.table is table
               for finder in sys.meta_path):
        sys.meta_path.insert(0, MovedModules(table))
