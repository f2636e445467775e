"""The collector paused for a block and given back as it was."""

from __future__ import annotations

import gc

import pytest

from zenomission.collector import collector_paused


def test_the_collector_is_off_in_the_block_and_back_on_after_however_it_ends() -> None:
    assert gc.isenabled()
    with collector_paused():
        assert not gc.isenabled()
    assert gc.isenabled()
    with pytest.raises(KeyError), collector_paused():
        raise KeyError("x")
    assert gc.isenabled()


def test_a_collector_off_before_stays_off() -> None:
    gc.disable()
    try:
        with collector_paused():
            assert not gc.isenabled()
        assert not gc.isenabled()
    finally:
        gc.enable()


def test_a_decorated_function_runs_with_the_collector_off() -> None:
    @collector_paused()
    def state() -> bool:
        return gc.isenabled()

    assert state() is False
    assert gc.isenabled()
