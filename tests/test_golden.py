"""Golden walks: the logged arrays of four short walks, bit for bit.

See ``tests/golden_walks.py`` for what is compared and how to update the
references when a change is meant to change the walks.
"""

import numpy as np
import pytest

from golden_walks import (
    GOLDEN_LOGS, GOLDEN_WALKS, drake_version, golden_record, load_references,
    simulate_golden_walk)

# Across Drake releases the same walk agrees to rounding, not to the bit:
# over 2 s the final state is compared to this tolerance (radians, metres
# and their rates) when this Drake version has no hashes of its own.
# Measured between Drake 1.51.1 and 1.58.0 (tests/golden_walks.py prints it):
# largest final-state difference 7.2e-13 (default, bent_knee_damped's walk),
# 4.2e-13 (compensated, the default until 18 December 2026), 2.3e-12
# (paper_exact), 1.3e-11 (paper_contact); the tolerance leaves a factor of about 80. A
# release that moves a walk by more changes it beyond rounding: give it its
# own references (docs/versions.md).
CROSS_VERSION_ATOL = 1e-9


@pytest.fixture(scope="module")
def references():
    references = load_references()
    assert references, "tests/golden/walks.json is missing: run python tests/golden_walks.py --update"
    return references


@pytest.mark.parametrize("name", sorted(GOLDEN_WALKS))
def test_golden_walk_is_unchanged(name, references):
    record = golden_record(simulate_golden_walk(name, GOLDEN_WALKS[name]))
    version = drake_version()
    if version in references:
        expected = references[version][name]
        assert record["samples"] == expected["samples"]
        for log_name in GOLDEN_LOGS:
            assert record["sha256"][log_name] == expected["sha256"][log_name], (
                f"{name}: logged '{log_name}' differs from Drake {version}'s golden reference")
    else:
        # A Drake release without its own hashes: the newest reference, to a tolerance.
        newest = max(references, key=lambda v: tuple(int(p) for p in v.split(".")))
        expected = references[newest][name]
        assert record["final_time_s"] == pytest.approx(expected["final_time_s"], abs=1e-9)
        np.testing.assert_allclose(record["final_state"], expected["final_state"],
                                   atol=CROSS_VERSION_ATOL, rtol=0)


def test_golden_walks_differ_from_each_other(references):
    # The walks are different controllers: a golden test whose
    # walks coincided would not guard what it claims to.
    any_version = next(iter(references.values()))
    digests = {any_version[name]["sha256"]["state"] for name in GOLDEN_WALKS}
    assert len(digests) == len(GOLDEN_WALKS)


def test_references_of_drake_versions_agree(references):
    """Each pair of Drake versions' stored walks end in the same state to the
    cross-version tolerance (the check a version without references gets)."""
    versions = sorted(references)
    for name in GOLDEN_WALKS:
        for index, first in enumerate(versions):
            for second in versions[index + 1:]:
                assert references[first][name]["samples"] == references[second][name]["samples"]
                np.testing.assert_allclose(
                    references[first][name]["final_state"], references[second][name]["final_state"],
                    atol=CROSS_VERSION_ATOL, rtol=0, err_msg=f"{name}: Drake {first} and {second}")
