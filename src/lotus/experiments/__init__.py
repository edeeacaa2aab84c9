"""Experiments: configs, training runs with checkpoints and logs, evaluation, recording.

Import the submodules directly (``lotus.experiments.train``, ``.evaluate`` ...); this package
imports nothing heavy so that ``lotus`` starts fast.
"""
