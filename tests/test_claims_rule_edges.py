"""How a claim's verdict is written (model §8): the numbers beside it, the note, the
Holm-adjusted p of the claimed side, a group that can only tell against, refused groupings,
and what a claim without evidence or rows says."""

from __future__ import annotations

import numpy as np
import pytest

from test_claims import H, at, frame, sample, with_p
from touchdown.experiments.report.claims import (
    ClaimResult,
    Evidence,
    decide,
    missing_policies,
)
from touchdown.paired import Contrast


def test_numbers_list_every_piece_with_its_adjusted_claimed_side_p() -> None:
    up, near = with_p(0.001), with_p(0.004)
    result = decide("c", [sample(up), sample(near)])
    # Holm: the smaller p doubled (0.002), the larger kept (0.004); no note, "; " between
    assert result.numbers == "x +1.00 [+1.00, +1.00] p 0.0020; x +1.00 [+1.00, +1.00] p 0.0040"
    assert result.verdict == "holds"
    noted = decide("c", [sample(up)], note="n")
    assert noted.numbers == "n; x +1.00 [+1.00, +1.00] p 0.0010"


def test_a_group_that_only_tells_against_never_makes_the_claim_hold() -> None:
    up = sample(with_p(0.001))
    assert decide("c", [up]).verdict == "holds"
    assert decide("c", [up], against=[0]).verdict == "not resolved at 10 grids"
    with pytest.raises(ValueError, match="^decide needs one group per piece of evidence$"):
        decide("c", [up, up], groups=[0])


def test_a_claim_without_evidence_says_so() -> None:
    assert decide("c", []) == ClaimResult("c", "", "not tested: no paired evidence")


def test_evidence_text_has_two_digits_and_names_only_a_non_zero_threshold() -> None:
    boot = with_p(0.001)
    contrast = Contrast(10, 0.5234, 0.3111, 0.7444, boot)
    assert Evidence("x", contrast).text() == "x +0.52 [+0.31, +0.74]"
    assert Evidence("x", contrast, threshold=-0.25).text() == "x +0.52 [+0.31, +0.74] vs -0.25"
    assert Evidence("x", contrast).text(3) == "x +0.523 [+0.311, +0.744]"


def test_missing_policies_names_every_absent_one() -> None:
    data = frame(at(H, mean=0))
    where = "at (15, 5)"
    got = missing_policies(data, ["mean", "cvar", "entropic-max", "cvar"], where)
    assert got == "no rows of cvar, entropic-max at (15, 5)"
    assert missing_policies(data.iloc[:0], ["mean"], "here") == "no rows here"
    assert missing_policies(data, ["mean"], where) is None
    assert np.all(data["policy"] == "mean")


def test_a_paired_difference_resamples_with_seed_zero_by_default() -> None:
    from test_claims_edges import two_policies
    from touchdown.experiments.report.claims import difference

    data = two_policies()
    default = difference(data, "entropic-max", "mean", "mean", 0.5).contrast.boot
    zero = difference(data, "entropic-max", "mean", "mean", 0.5, seed=0).contrast.boot
    one = difference(data, "entropic-max", "mean", "mean", 0.5, seed=1).contrast.boot
    assert default is not None and np.array_equal(default, zero)
    assert not np.array_equal(default, one)
