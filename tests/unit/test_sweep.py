"""The sweep's variants: LAW[/POLICY[/GAINS]] parsed and checked once."""
import pytest

from tturt.studies.sweep import PRESET_GAINS, parse_variant


@pytest.mark.parametrize("text, preset, expected", [
    ("pd", None, ("pd", "paper", "table1")),
    ("pdsmc/predictive", None, ("pdsmc", "predictive", "table1")),
    ("pdsmc/rate-gate/tuned", None, ("pdsmc", "rate-gate", "tuned")),
    ("pdsmc/predictive", "real-water", ("pdsmc", "predictive", PRESET_GAINS)),  # a preset's gains by default
    ("pdsmc/predictive/table1", "real-water", ("pdsmc", "predictive", "table1")),
])
def test_a_variant_names_law_policy_and_gains_with_defaults(text, preset, expected):
    assert parse_variant(text, preset) == expected


@pytest.mark.parametrize("text, preset, message", [
    ("pdsmc/paper/preset", None, "gains 'preset' takes the preset's: give a preset too"),
    ("pdsmc/paper/tuned/x", None, "a variant is LAW[/POLICY[/GAINS]]"),
    ("/paper", None, "a variant is LAW[/POLICY[/GAINS]]"),
    ("pid", None, "controller"),
    ("pd/sometimes", None, "switching_policy"),
    ("pd/paper/nope", None, "unknown gains 'nope'"),
])
def test_a_bad_variant_is_refused_when_parsed(text, preset, message):
    """'preset' gains without a preset used to pass parse_variant (it stood in a preset of True)."""
    with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("]", r"\]")):
        parse_variant(text, preset)
