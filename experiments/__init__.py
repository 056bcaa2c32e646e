"""The upper layer: the ``releq`` command line, benchmarks, tuning, robustness and the figure scripts.

It uses :mod:`releq_gym` and :mod:`agents`; nothing below imports it. ``python -m experiments`` runs
the ``releq`` command (:mod:`experiments.cli`). Importing this package imports nothing else.
"""
