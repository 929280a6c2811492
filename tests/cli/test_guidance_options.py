"""The guidance flags (cli/planning_options.py) build the CollisionGuidance they name: the trust
region --guidance-clip, the joint limits --guidance-limits and --guidance-self-contact are off unless
given, and a bad value is a one-line error from the guidance."""
import argparse

import pytest

from lit_symplan.cli.planning_options import add_guidance_args, guidance_from_args


def parse(*argv):
    ap = argparse.ArgumentParser()
    add_guidance_args(ap)
    return guidance_from_args(ap.parse_args(list(argv)))


def test_the_clip_flag_reaches_the_guidance_and_is_off_by_default():
    assert parse() is None
    assert parse("--guidance-weight", "2").clip is None
    g = parse("--guidance-weight", "2", "--guidance-clip", "0.5")
    assert (g.weight, g.clip, g.describe()["clip"]) == (2.0, 0.5, 0.5)
    with pytest.raises(ValueError, match="clip must be None \\(off\\) or a finite number > 0, got 0.0"):
        parse("--guidance-weight", "2", "--guidance-clip", "0")


def test_the_limits_and_self_contact_flags_reach_the_guidance_and_are_off_by_default():
    g = parse("--guidance-weight", "1")
    assert (g.limits, g.limits_margin, g.self_contact) == (0.0, 0.05, False)
    g = parse("--guidance-weight", "1", "--guidance-limits", "2", "--guidance-limits-margin", "0.1",
              "--guidance-self-contact")
    assert (g.limits, g.limits_margin, g.self_contact) == (2.0, 0.1, True)
    assert {k: g.describe()[k] for k in ("limits", "limits_margin", "self_contact")} == {
        "limits": 2.0, "limits_margin": 0.1, "self_contact": True}
    with pytest.raises(ValueError, match="guidance limits weight must be a finite number >= 0, got -1.0"):
        parse("--guidance-weight", "1", "--guidance-limits", "-1")
