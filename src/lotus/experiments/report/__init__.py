"""Reports of sweeps: the paper's tables and figures (``lotus report``) and the cost of each
encoder (``lotus cost``).

- ``collect``: reading sweep folders (finished runs, and the ones that are not).
- ``tables``: generalisation (Table III) and long tasks (Table XIII).
- ``significance``: Wilcoxon signed-rank tests against a reference (Tables V-VI).
- ``curves``: learning curves (Fig. 4).
- ``embeddings``: the task embedding space (Fig. 9).
- ``cost``: ``lotus cost``, seconds per update and peak memory (Tables XI-XII).
- ``run_plot``: one run's curves (``lotus plot``).

The ``lotus report`` command itself is ``lotus.cli.report``.
"""
