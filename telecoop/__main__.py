"""``python -m telecoop``: the ``telecoop`` command (:mod:`telecoop.cli`)."""

from telecoop.cli import main

main()
