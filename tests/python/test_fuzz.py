"""A seeded subset of validation/fuzz_scenes.py: random small scenes, started on a random flow with
randomly moving bodies, either run 300 steps with finite fields (and, fully periodic, conserved
momentum) or stop with a message naming its class; none may crash, produce NaN or leak momentum, and
none inside the stability map's stable region may stop as unstable. Four seeds in ten add a
fault: a non-finite sphere position, a push beyond the repulsion's strength, a truncated checkpoint,
a bad Threads property; each must be refused with a message naming its class, or (the push) run
correctly. The full set: python validation/fuzz_scenes.py (300 seeds)."""

import collections
import os
import sys

import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "validation"))
import fuzz_scenes  # noqa: E402


@pytest.mark.parametrize("platform_name", ["Reference", "CPU"])
def test_random_scenes_run_or_stop_with_a_message(platform_name):
    outcomes = collections.Counter()
    failures = []
    for seed in range(30):
        outcome, detail = fuzz_scenes.run(seed, platform_name)
        outcomes[outcome] += 1
        outcomes["ran inside"] += outcome == "ran" and detail.endswith("inside the stability map's stable region")
        if outcome == "FAILED":
            failures.append("seed %d: %s" % (seed, detail))
    assert not failures, "\n".join(failures)
    # the subset exercises both ends: scenes that run and inputs that are refused
    assert outcomes["ran"] >= 10 and outcomes["refused"] >= 5
    assert outcomes["ran inside"] >= 5  # the instability rule has scenes to judge (7 of these 30)
    faults = collections.Counter(fuzz_scenes.fault_of(seed) for seed in range(30))
    assert sum(faults.values()) - faults["none"] >= 5  # and faults to survive
