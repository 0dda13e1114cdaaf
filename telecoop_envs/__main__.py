"""``python -m telecoop_envs``: the ``telecoop`` command (:mod:`telecoop_envs.cli`)."""

from telecoop_envs.cli import main

main()
