"""The guidance flags (cli/planning_options.py) build the CollisionGuidance they name: the trust
region --guidance-clip is off unless given, and a bad value is a one-line error from the guidance."""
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
