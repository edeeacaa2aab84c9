"""Fixtures every test gets."""

from __future__ import annotations

import pytest
import torch


@pytest.fixture(autouse=True)
def one_thread():
    # Tiny networks: one thread is faster and immune to other processes on a small machine.
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@pytest.fixture
def unreferenced_formulas_freed():
    # Interning keeps the newest formulas alive for speed; tests of freeing turn that off.
    from lotus.ltl.formula import DEFAULT_RECENT_KEPT, keep_recent

    keep_recent(0)
    yield
    keep_recent(DEFAULT_RECENT_KEPT)
