"""pick_domain_id: distinct ids first; once all were handed out, ids free again are reused
(a fault suite runs hundreds of graphs in one process); busy ids never."""

from __future__ import annotations

import pytest

from refuel_graph import testing


def test_ids_are_distinct_until_exhausted_then_free_ones_are_reused(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    busy = {testing.MIN_TEST_DOMAIN + 3}
    monkeypatch.setattr(testing, "_issued", set())
    monkeypatch.setattr(testing, "domain_in_use", lambda d: d in busy)
    span = testing.MAX_TEST_DOMAIN - testing.MIN_TEST_DOMAIN + 1
    first = [testing.pick_domain_id() for _ in range(span - len(busy))]
    assert len(set(first)) == len(first) and not busy & set(first)
    # Every free id has been handed out: the next ones are reused, never the busy one.
    again = [testing.pick_domain_id() for _ in range(5)]
    assert set(again) <= set(first) and not busy & set(again)


def test_all_busy_raises(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(testing, "_issued", set())
    monkeypatch.setattr(testing, "domain_in_use", lambda d: True)
    with pytest.raises(RuntimeError, match="no free ROS domain id"):
        testing.pick_domain_id()
