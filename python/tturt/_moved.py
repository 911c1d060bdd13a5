"""The modules' old import paths, kept for one release (the release after 0.3.0 moved the flat modules
into subpackages): `import tturt.simulation` is `tturt.run.simulation`, with a
DeprecationWarning naming the new path. One table, one import hook."""
from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import sys
import warnings

#: old module (tturt.X) -> where it lives now.
MOVED = {
    "tturt.jsonio": "tturt.files.jsonio", "tturt.export": "tturt.files.export",
    "tturt.scenarios": "tturt.model.scenarios", "tturt.water": "tturt.model.water",
    "tturt.metrics": "tturt.run.metrics", "tturt.simulation": "tturt.run.simulation", "tturt.runs": "tturt.run.runs",
    "tturt.sweep": "tturt.studies.sweep", "tturt.plots": "tturt.studies.plots",
    "tturt.stability_map": "tturt.studies.stability_map", "tturt.tuning": "tturt.studies.tuning",
    "tturt.daemons": "tturt.vehicle.daemons", "tturt.keys": "tturt.vehicle.keys", "tturt.lcmlog": "tturt.vehicle.lcmlog",
    "tturt.replay": "tturt.vehicle.replay", "tturt.sil": "tturt.vehicle.sil", "tturt.config": "tturt.vehicle.config",
}


_OWN_SPECS: dict = {}


class _Alias(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Finds an old name and loads it as the module at its new place (the same object)."""

    def find_spec(self, fullname, path=None, target=None):
        if fullname not in MOVED:
            return None
        return importlib.machinery.ModuleSpec(fullname, self)

    def create_module(self, spec):
        new = MOVED[spec.name]
        warnings.warn(f"{spec.name} moved to {new}; the old name goes in the next release",
                      DeprecationWarning, stacklevel=3)
        module = importlib.import_module(new)
        _OWN_SPECS[module.__name__] = module.__spec__  # by name: two threads may import two old names
        return module

    def exec_module(self, module):
        # The new module ran already; the import system has just set its __spec__ to the
        # old name's, under which its relative imports would resolve from tturt: put back its own.
        module.__spec__ = _OWN_SPECS[module.__name__]


def install() -> None:
    if not any(isinstance(finder, _Alias) for finder in sys.meta_path):
        sys.meta_path.append(_Alias())
    # An old name that is also one of the root's functions (tturt.sweep): registered now,
    # silently, so that importing it never rebinds tturt.sweep from the function to the module.
    root = sys.modules["tturt"]
    for old, new in MOVED.items():
        short = old.rpartition(".")[2]
        if old not in sys.modules and callable(getattr(root, short, None)):
            sys.modules[old] = importlib.import_module(new)
