"""The TeleCoop application: the ``telecoop`` command and what it runs above the library.

The layers, from the bottom: ``assets``, ``run_tools``, ``controllers`` and
``telecoop_envs`` (the library: envs, physics, channel), then their users
(``scripted_operators``, ``learned_operators``, ``benchmarks``), then this package, which
imports any of them. Nothing below imports it (``tests/test_layers.py``).
"""

import importlib.metadata

try:
    __version__ = importlib.metadata.version("telecoop")  # setup.cfg's version, as installed
except importlib.metadata.PackageNotFoundError:  # run from a source tree that was never installed
    __version__ = "unknown"
