"""The seed sets of the learned-operator pipeline, and what each is for. They never
overlap, so no number in a table comes from an episode that training or the choice of a
checkpoint saw:

- training envs: ``seed``, ``seed + 1``... (the run's seed, 0 by default);
- :data:`SELECTION_SEED`, 1000...: the evaluations during training, which choose the
  best checkpoint (``best_model.zip``);
- :data:`REPORT_SEED`, 3000...: every reported table (``learned_operators.evaluate``, the
  RL baseline card), which neither training nor selection sees;
- :data:`UNSEEN_SEED`, 4000...: a second report set (``learned_operators.evaluate
  --seed-set unseen``). The scripted bases of the residuals were designed by people who
  had read the report seeds' tables; these seeds no design, training or selection looked
  at, so an operator that holds only on the report seeds shows it here;
- :data:`DEMONSTRATION_SEED`, 5000...: the demonstrations recorded for behaviour cloning.

Before 0.14.0 the tables were reported on the selection seeds.
"""

SELECTION_SEED = 1000
REPORT_SEED = 3000
UNSEEN_SEED = 4000
DEMONSTRATION_SEED = 5000
