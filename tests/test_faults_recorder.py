"""Suite 8 (recorder integrity) on a small count: a stop signal loses nothing, a SIGKILLed or
truncated bag is never scored as whole and repair recovers every whole chunk (counted by the
mcap stream reader, read back with rosbags)."""

from __future__ import annotations

from refuel_evaluation.faults import recorder_integrity
from refuel_evaluation.faults.common import Profile


def test_recorder_integrity_small() -> None:
    result = recorder_integrity.run_suite(Profile.QUICK, 7, kills=1, truncations=4,
                                          signal_trials=1)
    assert result.passed, result.failures
    figures = result.figures
    for stop in figures["stop_signals"]:
        assert stop["recorder_exit"] == 0 and stop["integrity"] == "complete"
        assert stop["recorded"][recorder_integrity.FINISHED_TOPIC] == (
            recorder_integrity.FINISHED_COUNT)
        assert stop["recorded"][recorder_integrity.STREAM_TOPIC] > 0
    kills = figures["kills"]
    assert kills["scored_whole"] == 0
    assert kills["repaired_messages"] == kills["whole_chunk_messages"]
    assert kills["whole_chunk_messages"][0] > 0
    assert figures["truncations"]["trials"] == 4
    assert figures["truncations"]["scored_whole"] == 0
    assert figures["truncations"]["all_whole_chunks_recovered"]
