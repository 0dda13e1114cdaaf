"""Run infrastructure, below every package that runs experiments (``learned_operators``,
``benchmarks``): independent cells on a chosen backend (:mod:`run_tools.parallel`), a
result as a JSON file with the machine it ran on (:mod:`run_tools.results_file`), and
figures (:mod:`run_tools.figures`). It imports nothing of the suite."""
