"""Policies and scores of the user's own, and the spec text every policy is read from
(issue 20, findings 6 and 9): declared settings, settings a score never reads, the
``--import`` hint, and malformed specs refused in one line.
"""

from __future__ import annotations

import pytest

import touchdown as td
from touchdown.cli import main
from touchdown.errors import TouchdownError
from touchdown.planners import OneStepPlanner
from touchdown.policies import (
    LABELS,
    POLICY_BUILDERS,
    POLICY_SETTINGS,
    PolicySpec,
    expand_policies,
    reads_argument,
)
from touchdown.scores import SCORES

SMALL = td.Params(rows=8, cols=8, z0=6, z_upd=4)


@pytest.fixture
def mine():
    """A score that ignores α, one that reads it, and a policy declaring ``width``."""
    seen: list[int] = []

    @td.register_score("lcb2-test")
    def lcb2(mu, sigma, reachable, *, beta, alpha):
        return mu - 2.0 * sigma

    @td.register_score("quantile-test")
    def quantile(mu, sigma, reachable, *, beta, alpha):
        return mu - alpha * sigma

    def build(spec, params, terrain):
        seen.append(spec.option("width"))
        return OneStepPlanner(params, score="lcb2-test")

    td.register_policy("greedy-lcb-test", build, settings={"width": 1, "alpha": None})
    yield seen
    for name in ("lcb2-test", "quantile-test"):
        SCORES.pop(name, None)
    POLICY_BUILDERS.pop("greedy-lcb-test", None)
    POLICY_SETTINGS.pop("greedy-lcb-test", None)
    LABELS.pop("greedy-lcb-test", None)


def test_a_user_policy_takes_the_settings_it_declares(mine):
    spec = PolicySpec.parse("greedy-lcb-test:width=2")
    assert spec.option("width") == 2 and isinstance(spec.option("width"), int)
    assert spec.key == "greedy-lcb-test:width=2" and PolicySpec.parse(spec.key) == spec
    assert PolicySpec.parse("greedy-lcb-test").option("width") == 1  # its default
    assert PolicySpec.parse("greedy-lcb-test:alpha=0.3").alpha == 0.3  # declared, built-in
    td.run_episode(spec, td.make_terrain(SMALL, 0), SMALL)
    assert mine == [2]
    # two specs of different settings are two policies
    assert len(expand_policies(["greedy-lcb-test:width=2", "greedy-lcb-test:width=3"])) == 2


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("greedy-lcb-test:widht=2", "(did you mean 'width'?)"),
        ("greedy-lcb-test:width=x", "bad value 'x' for setting 'width'"),
        ("greedy-lcb-test:width", "needs a value: width=VALUE"),
        ("greedy-lcb-test:width=2:width=3", "option 'width' is given twice"),
        ("greedy-lcb-test:iterations=5", "iterations does not apply to policy 'greedy-lcb-test'"),
        ("lcb2-test:alpha=0.3", "your score 'lcb2-test' never reads alpha"),
        ("lcb2-test:beta=2", "never reads beta"),
        ("mcts-blackbox:score=lcb2-test:alpha=0.3", "never reads alpha"),
    ],
)
def test_keys_a_user_policy_or_score_does_not_take_are_refused(mine, text, needle):
    with pytest.raises(TouchdownError) as info:
        PolicySpec.parse(text)
    assert needle in str(info.value)


def test_a_user_score_that_reads_alpha_takes_it(mine):
    assert PolicySpec.parse("quantile-test:alpha=0.3").alpha == 0.3
    assert not reads_argument(SCORES["lcb2-test"], "alpha")
    assert reads_argument(SCORES["quantile-test"], "alpha")
    assert reads_argument(lambda mu, sigma, reachable, **kw: mu, "alpha")  # cannot tell


def test_settings_declarations_are_checked():
    with pytest.raises(TouchdownError, match="setting 'depth' is touchdown's own"):
        td.register_policy("bad-test", lambda s, p, t: None, settings={"depth": 2})
    with pytest.raises(TouchdownError, match="must be a bool, int, float or str"):
        td.register_policy("bad-test", lambda s, p, t: None, settings={"w": [1]})
    assert "bad-test" not in POLICY_BUILDERS


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("cvar:alpha", "policy option 'alpha' in 'cvar:alpha' needs a value: alpha=VALUE"),
        ("cvar:alpha=", "needs a value"),
        ("mean:explore:explore", "option 'explore' is given twice in 'mean:explore:explore'"),
        ("cvar:alpha=0.2:alpha=0.3", "option 'alpha' is given twice"),
        (":alpha=0.2", "has no policy name"),
    ],
)
def test_malformed_specs_are_refused(text, needle):
    with pytest.raises(TouchdownError) as info:
        PolicySpec.parse(text)
    assert needle in str(info.value)


def test_an_empty_item_of_a_policy_list_is_refused(capsys):
    with pytest.raises(TouchdownError, match="empty policy spec"):
        expand_policies(["mean", ""])
    assert (
        main(["compare", "--policies", "mean,", "--grids", "1", "--rows", "6", "--cols", "6"]) == 2
    )
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "empty policy spec in the list" in err


def test_an_unknown_policy_suggests_import():
    with pytest.raises(TouchdownError) as info:
        PolicySpec.parse("greedy-lcb")
    assert "--import MODULE" in str(info.value)
    with pytest.raises(TouchdownError) as info:  # a close match is suggested instead
        PolicySpec.parse("entropic-mux")
    assert "did you mean 'entropic-max'" in str(info.value)
