"""Optuna hyperparameter search for PPO on the releq tasks, in rl-baselines3-zoo style.

As the zoo's ``--optimize``: a TPE sampler over the zoo's PPO search space (narrowed where the
task demands, see :func:`sample_ppo_params`), a median pruner on intermediate validation returns,
each trial a short training run of :func:`agents.training.train` scored by the mean **raw**
return of its last validation (validation seeds ``5000 + k``, never the test seeds). The study is
stored (by default in SQLite in ``--out``) so that it can be resumed and inspected, and every trial
is written to a CSV.

Usage (``releq tune`` takes the same flags)::

    python -m experiments.tune --env ReleqSatellite-v0 --trials 12 --timesteps 60000 \\
        --out experiments/results/tune

Distributed: ``--storage`` names a shared Optuna storage, an RDB URL (``sqlite:///study.db``,
``postgresql://user:pw@host/db``) or a journal file (any other path; Optuna's
``JournalStorage`` with a ``JournalFileBackend``, safe for several processes on one machine or
on a shared file system), and ``--study-name`` the study; every command started with the same
pair joins one study, on any number of machines. ``--n-workers K`` starts K local worker
processes that share the trials of this command (``--trials`` in all). The sampler and the
median pruner read every worker's trials from the storage, so pruning compares across workers,
and the report is written from the whole study.

:func:`write_report` writes ``trials_<env>.csv``, ``summary_<env>.json`` and ``best_<env>.yml``;
the budget actually used for ``experiments/hyperparams/ppo.yml`` is stated in
``experiments/results/tune2/README.md`` (the search under the final reward).
"""

from __future__ import annotations

from .command import add_arguments, main, run_from_args
from .report import plot_history, write_report
from .space import sample_ppo_params
from .study import objective, open_storage, run_study, study_location

__all__ = [
    "add_arguments",
    "main",
    "objective",
    "open_storage",
    "plot_history",
    "run_from_args",
    "run_study",
    "sample_ppo_params",
    "study_location",
    "write_report",
]
