"""Parameter-table validation: every bad entry is named in the error."""

import re

import pytest

from models.humanoid import DEFAULT_PARAMETERS_PATH, load_humanoid_params

TEXT = DEFAULT_PARAMETERS_PATH.read_text()


def _write(tmp_path, text):
    path = tmp_path / "params.yaml"
    path.write_text(text)
    return path


def _replace(old, new):
    assert TEXT.count(old) == 1, old
    return TEXT.replace(old, new)


def test_committed_table_is_table1():
    p = load_humanoid_params()
    assert p.body_mass == pytest.approx(63.8, abs=1e-12)
    assert p.standing_height == pytest.approx(1.70, abs=1e-12)
    assert p.hip_half_width == 0.135 and p.ankle_height == 0.07
    assert p.friction == 0.7


@pytest.mark.parametrize("old, new, entry", [
    ("  head:        {length: 0.24, mass: 4.5,  damping: 0.5}",
     "  head:        {length: 0.24, mass: -4.5,  damping: 0.5}",
     "table1.head.mass"),
    ("  upper_leg:   {length: 0.38, mass: 7.3,  damping: 10.0}",
     "  upper_leg:   {length: 0.0, mass: 7.3,  damping: 10.0}",
     "table1.upper_leg.length"),
    ("  hand:        {length: 0.18, mass: 0.4,  damping: 2.0}",
     "  hand:        {length: 0.18, mass: 0.4,  damping: 2.0}\n  tail: "
     "{length: 1.0, mass: 1.0, damping: 1.0}",
     "table1.tail"),
    ("  hand:        {length: 0.18, mass: 0.4,  damping: 2.0}",
     "  hand:        {length: 0.18, mass: 0.4,  damping: 2.0, color: 1}",
     "table1.hand.color"),
    ("effort_limit: 5000.0", "effort_limit: 5000.0\nwings: 2",
     "wings"),
    ("  upper_leg:   {shape: cylinder, radius: 0.075}",
     "  upper_leg:   {shape: cylinder, radius: -0.075}",
     "solids.upper_leg.radius"),
    ("  upper_leg:   {shape: cylinder, radius: 0.075}",
     "  upper_leg:   {shape: cone, radius: 0.075}",
     "solids.upper_leg.shape"),
    ("  knee:              [0.0, 2.4]", "  knee:              [-0.2, 2.4]",
     "joint_limits.knee"),
    ("  neck:              [-0.8, 0.8]", "  neck:              [0.8, -0.8]",
     "joint_limits.neck"),
    ("  neck:              [-0.8, 0.8]", "", "joint_limits.neck"),
    ("totals: {mass: 63.8, height: 1.70}", "totals: {mass: 64.0, height: 1.70}",
     "totals.mass"),
    ("totals: {mass: 63.8, height: 1.70}", "totals: {mass: 63.8, height: 1.8}",
     "totals.height"),
    ("  sole_width: 0.09 ", "  sole_width: zero ", "foot.sole_width"),
    ("  friction: 0.7 ", "  friction: 0.0 ", "contact.friction"),
])
def test_bad_entry_is_named(tmp_path, old, new, entry):
    path = _write(tmp_path, _replace(old, new))
    with pytest.raises(ValueError, match=re.escape(f"'{entry}"
                                                    )) as info:
        load_humanoid_params(path)
    assert str(path) in str(info.value)
    assert "\n" not in str(info.value)


def test_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="nowhere.yaml"):
        load_humanoid_params(tmp_path / "nowhere.yaml")


def test_not_yaml(tmp_path):
    path = _write(tmp_path, "table1: [unclosed\n")
    with pytest.raises(ValueError, match="YAML"):
        load_humanoid_params(path)
