"""The tools layer shared by the command-line programs (``python -m sb3_dair``, the curriculum, the generalisation
table, the zoo launcher):

- :mod:`~sb3_dair.tools.args`: the one parser of ``key:value`` / ``key=value`` arguments and config strings (Python
  literals plus an allow-list of names; nothing is ever evaluated as code);
- :mod:`~sb3_dair.tools.algorithms`: the one algorithm registry;
- :mod:`~sb3_dair.tools.model_files`: loading model zips without running their pickles;
- :mod:`~sb3_dair.tools.model_zip`: one model zip read once (:class:`~sb3_dair.tools.model_zip.ModelFile`), full
  or slim, handed to every check and the loader;
- :mod:`~sb3_dair.tools.slim_model`: slim (policy-only) model files, written and converted only once verified;
- :mod:`~sb3_dair.tools.task_record`: the task a model was trained on, recorded on save and checked on load;
- :mod:`~sb3_dair.tools.run_files`: a run's ``VecNormalize`` statistics, replay buffers and rl_zoo3 ``config.yml``,
  read without running code;
- :mod:`~sb3_dair.tools.files`: atomic writes and checkpoints that survive a kill;
- :mod:`~sb3_dair.tools.tables`: the one table writer (pandas).
"""
