"""The TeleCoop application: the ``telecoop`` command and what it runs above the library.

The layers, from the bottom: ``controllers`` and ``telecoop_envs`` (the library: envs,
physics, channel), then their users (``scripted_operators``, ``learned_operators``,
``benchmarks``), then this package, which imports any of them. Nothing below imports it.
"""
