"""(f) The claims table: every claim a product declares, decided by paired bootstraps (model §8).

A claim compares two policies (or groups of them) on the same grids. Its evidence is one or
more paired differences ("pieces"), each with its paired-bootstrap sample (grids resampled,
:mod:`touchdown.paired`, :data:`CLAIM_RESAMPLES` resamples), the side of a threshold the
claim expects (0 for "better than", −:data:`MARGIN` for "at least as well as") and a 95 %
percentile interval for the reader. The verdict rule, the same for every claim:

* each piece has two one-sided bootstrap p-values (:func:`touchdown.paired.sign_pvalues`):
  that it lies on the claimed side, and that it lies on the other; a resampled difference
  within :data:`TOLERANCE` of the threshold is a tie and counts against both, so the point
  mass at exactly 0 of a P1 difference (two policies landing alike on the grids that set
  P1) never decides a side;
* Holm's step-down procedure runs over the claim's pieces on each side separately at
  family-wise level :data:`LEVEL`: a piece **holds** where its claimed-side p-value is
  rejected, **fails** where its other-side p-value is, and is **unresolved** otherwise;
* the pieces fall in groups (one group unless the claim asks for one case among several):
  the claim **holds** when every piece of some group holds (of the only group, usually),
  **does not hold** when every group has a failing piece, and is **not resolved at N
  grids** otherwise (N the fewest grids behind any piece); a group that can only tell
  against the claim never makes it hold and counts as failing when all its pieces fail;
* a p-value is called only after Monte Carlo standard errors are added to it (3 at the cap,
  4 at the looks before it), and while the verdict would differ with them subtracted the
  close pieces double their resamples, up to MAX_RESAMPLES (:func:`resolve`); a claim
  still that close at the cap is not resolved, its close pieces marked "borderline at N
  resamples" (:func:`borderline`);
* a claim whose rows are absent is **not tested: <what is missing>**, never "holds".

So a claim's "holds" and its "does not hold" each err with probability at most LEVEL, and
a verdict can change with the bootstrap seed only where a piece's p-value lies within a few
Monte Carlo errors at MAX_RESAMPLES of 3 such errors from its threshold (model §8 states the
band; ``benchmarks/verdict_stability.py`` re-decides every claim of a results folder under
ten bootstrap seeds and counts changes).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from touchdown.experiments.report.base import Report, Rows, aligned, label, regime
from touchdown.paired import (
    TIE_TOLERANCE,
    Contrast,
    holm,
    interval,
    linear_contrast,
    sign_pvalues,
)
from touchdown.params import Params
from touchdown.policies import PolicySpec

#: Paired-bootstrap resamples behind every claim's p-values and interval.
CLAIM_RESAMPLES = 10_000
#: Most resamples a piece grows to (doubling from CLAIM_RESAMPLES) while its p-value is
#: within Monte Carlo error of its threshold (:func:`resolve`): there 3 standard errors of a
#: p-value near 0.025 are 4.7·10⁻⁴.
MAX_RESAMPLES = 1_000_000
#: Monte Carlo standard errors added to a bootstrap p-value before it is called, once its
#: piece can draw no more resamples (at MAX_RESAMPLES, or without ``more``; :func:`resolve`).
MC_Z = 3.0
#: Monte Carlo standard errors added while a piece can still draw more: a p-value on the line
#: strays that far at one of the seven looks before the cap with probability < 5·10⁻⁴, where
#: 3 at each could call it early on up to one seed in fifty (model §8).
MC_Z_LOOK = 4.0
#: Family-wise error of each side of a verdict (one-sided; Holm over the claim's pieces).
LEVEL = 0.025
#: A resampled difference within this of its threshold is a tie (against both sides).
TOLERANCE = TIE_TOLERANCE
#: Non-inferiority margin (landing-value units) of the claims worded "at least as well" or
#: "comparably or better": A − B is expected above −MARGIN (model §8).
MARGIN = 0.25
#: Policies whose landing values agree (within TIE_TOLERANCE) on at least this share of
#: their common grids coincide: a claim that counts policies names them and counts them once.
COINCIDE = 0.99

HOLDS = "holds"
FAILS = "does not hold"


@dataclass(frozen=True)
class Evidence:
    """One paired difference a claim rests on.

    Attributes:
        what: What is compared, e.g. ``Max σ expl − Mean, CE``.
        contrast: The difference with its interval and bootstrap sample.
        sign: +1 if the claim expects it above ``threshold``, −1 if below.
        threshold: The value the claim compares with (0 for "better than", −MARGIN for a
            non-inferiority claim).

    """

    what: str
    contrast: Contrast
    sign: int = 1
    threshold: float = 0.0

    def pvalues(self) -> tuple[float, float]:
        """(claimed side, other side): one-sided bootstrap p-values (module docstring)."""
        if self.contrast.boot is None:
            raise ValueError(f"evidence {self.what!r} has no bootstrap sample to decide on")
        above, below = sign_pvalues(self.contrast.boot, self.threshold, TOLERANCE)
        return (above, below) if self.sign > 0 else (below, above)

    @property
    def state(self) -> str:
        """``holds``, ``fails`` or ``unresolved`` as a family of one (module docstring)."""
        return piece_states([self])[0]

    def text(self, digits: int = 2) -> str:
        """``what +0.52 [+0.31, +0.74]`` (and ``vs −0.25`` against a non-zero threshold)."""
        c = self.contrast
        out = f"{self.what} {c.value:+.{digits}f} [{c.lo:+.{digits}f}, {c.hi:+.{digits}f}]"
        return out + (f" vs {self.threshold:+g}" if self.threshold else "")


def _classify(p: np.ndarray) -> list[str]:
    """States from ``[m, 2]`` (claimed side, other side) p-values, Holm per side."""
    hold = holm(p[:, 0]) <= LEVEL
    fail = holm(p[:, 1]) <= LEVEL
    return [
        "holds" if h else "fails" if f else "unresolved" for h, f in zip(hold, fail, strict=True)
    ]


def _can_grow(e: Evidence) -> bool:
    """Whether a piece can still draw more resamples (:func:`resolve`)."""
    return e.contrast.more is not None and _size(e) < MAX_RESAMPLES


def _bounds(pieces: Sequence[Evidence]) -> tuple[list[str], list[str], np.ndarray]:
    """Each piece's state with its Monte Carlo standard errors added to its p-values (``sure``)
    and subtracted from them (``hopeful``) — :data:`MC_Z_LOOK` of them while it can still grow,
    :data:`MC_Z` once it cannot — and its resamples ``[m]``.
    """
    p = np.array([e.pvalues() for e in pieces], dtype=np.float64).reshape(-1, 2)
    b = np.array([_size(e) for e in pieces], dtype=np.float64)
    z = np.array([MC_Z_LOOK if _can_grow(e) else MC_Z for e in pieces])[:, None]
    se = np.sqrt(p * (1.0 - p) / b[:, None])
    sure = _classify(np.minimum(1.0, p + z * se))
    hopeful = _classify(np.maximum(0.0, p - z * se))
    return sure, hopeful, b


def resolve(
    evidence: Sequence[Evidence],
    groups: Sequence[int] | None = None,
    against: Sequence[int] = (),
) -> tuple[list[Evidence], list[str]]:
    """The pieces (some with more resamples) and each one's state (module docstring).

    A p-value is compared with its Holm threshold only after Monte Carlo standard errors
    √(p(1 − p)/B) are added to it (:data:`MC_Z_LOOK` while its piece can grow, :data:`MC_Z`
    at the cap), so a decision is one that the resampling noise of B resamples cannot
    overturn. While the claim's verdict (over ``groups``, one group by
    default) would differ with the errors subtracted instead — a p-value within Monte Carlo
    error of a threshold that matters — the pieces whose state would differ draw twice their
    resamples (the first B kept, :class:`touchdown.paired.Growing`), up to
    :data:`MAX_RESAMPLES`; a piece far from its threshold is never re-drawn. Where the
    verdicts still differ at the cap the claim is borderline (:func:`borderline`) and its
    ``sure`` states leave it open: not resolved.
    """
    pieces = list(evidence)
    groups = [0] * len(pieces) if groups is None else list(groups)
    while True:
        sure, hopeful, b = _bounds(pieces)
        if _verdict(sure, groups, against) == _verdict(hopeful, groups, against):
            return pieces, sure
        unsure = [i for i, e in enumerate(pieces) if sure[i] != hopeful[i] and _can_grow(e)]
        if not unsure:
            return pieces, sure
        for i in unsure:
            c = pieces[i].contrast
            assert c.more is not None
            boot = c.more(int(min(MAX_RESAMPLES, 2 * b[i])))
            lo, hi = interval(boot)
            pieces[i] = replace(pieces[i], contrast=replace(c, lo=lo, hi=hi, boot=boot))


def borderline(
    pieces: Sequence[Evidence], groups: Sequence[int], against: Sequence[int] = ()
) -> list[int]:
    """The resolved pieces (:func:`resolve`) whose p-values are still within Monte Carlo error
    of a threshold that matters — the claim's verdict would differ with the errors subtracted
    — at the resamples they have: [] where the verdict is called.
    """
    sure, hopeful, _ = _bounds(pieces)
    if _verdict(sure, groups, against) == _verdict(hopeful, groups, against):
        return []
    return [i for i in range(len(pieces)) if sure[i] != hopeful[i]]


def _verdict(states: Sequence[str], groups: Sequence[int], against: Sequence[int] = ()) -> str:
    """``holds``, ``fails`` or ``open`` from the pieces' states and groups (module docstring):
    monotone in the sets of holding and failing pieces. A group in ``against`` can only
    count against the claim: it never makes it hold and counts as failing only when every
    one of its pieces fails.
    """
    by_group: dict[int, list[str]] = {}
    for group, state in zip(groups, states, strict=True):
        by_group.setdefault(group, []).append(state)
    if any(all(s == "holds" for s in g) for n, g in by_group.items() if n not in against):
        return "holds"
    if all(
        all(s == "fails" for s in g) if n in against else "fails" in g for n, g in by_group.items()
    ):
        return "fails"
    return "open"


def _size(e: Evidence) -> int:
    """Resamples behind a piece (pvalues() has already refused one without a sample)."""
    return 0 if e.contrast.boot is None else int(e.contrast.boot.size)


def piece_states(evidence: Sequence[Evidence]) -> list[str]:
    """Each piece's state, Holm over the pieces per side (:func:`resolve`)."""
    return resolve(evidence)[1] if evidence else []


@dataclass(frozen=True)
class ClaimResult:
    """A claim, the numbers that test it here, and its verdict."""

    claim: str
    numbers: str
    verdict: str

    def to_dict(self) -> dict[str, str]:
        """A row of the claims table."""
        return {"claim": self.claim, "numbers here": self.numbers, "verdict": self.verdict}


def decide(
    claim: str,
    evidence: Sequence[Evidence],
    note: str = "",
    any_of: bool = False,
    groups: Sequence[int] | None = None,
    against: Sequence[int] = (),
) -> ClaimResult:
    """The verdict of ``claim`` from its evidence (module docstring).

    ``groups`` gives each piece's group; without it the pieces are one group, or, with
    ``any_of``, each its own (the claim needs any one piece). The claim holds when every
    piece of some group holds and does not hold when every group has a failing piece. A
    group named in ``against`` can only tell against the claim: it fails when all its pieces
    fail, and never makes the claim hold.
    """
    if not evidence:
        return not_tested(claim, "no paired evidence")
    if groups is None:
        groups = list(range(len(evidence))) if any_of else [0] * len(evidence)
    if len(groups) != len(evidence):
        raise ValueError("decide needs one group per piece of evidence")
    evidence, states = resolve(evidence, groups, against)
    verdict = {"holds": HOLDS, "fails": FAILS}.get(
        _verdict(states, groups, against),
        f"not resolved at {min(e.contrast.n for e in evidence)} grids",
    )
    close = borderline(evidence, groups, against)
    numbers = "; ".join(
        f"{e.text()} p {p:.4f}" + (f" (borderline at {_size(e):,} resamples)" if i in close else "")
        for i, (e, p) in enumerate(zip(evidence, _adjusted(evidence), strict=True))
    )
    return ClaimResult(claim, f"{note}{'; ' if note else ''}{numbers}", verdict)


def _adjusted(evidence: Sequence[Evidence]) -> list[float]:
    """Holm-adjusted claimed-side p-values of the pieces (the p printed beside each)."""
    return [float(p) for p in holm([e.pvalues()[0] for e in evidence])]


def not_tested(claim: str, missing: str) -> ClaimResult:
    """A claim whose rows are absent."""
    return ClaimResult(claim, "", f"not tested: {missing}")


#: A claim is a function of the stored rows (it says itself which rows it needs).
Claim = Callable[[Rows], ClaimResult]


def evaluate(claims: Sequence[Claim], rows: Rows) -> list[ClaimResult]:
    """Every claim on ``rows``."""
    return [claim(rows) for claim in claims]


def claims_product(report: Report, results: Sequence[ClaimResult], rows: Rows) -> pd.DataFrame:
    """(f) The claims table."""
    table = pd.DataFrame([r.to_dict() for r in results])
    report.add(
        f"## (f) Claims of the paper, tested here (sensor `{rows.sensor}`)\n\n"
        "Each claim is decided by paired differences on the same grids (grids resampled, "
        f"{CLAIM_RESAMPLES} paired-bootstrap resamples): each difference has a one-sided "
        "bootstrap p-value for the claimed side and one for the other (a resampled "
        f"difference within {TOLERANCE:g} of the threshold counts against both, and "
        f"{MC_Z:g} Monte Carlo standard errors ({MC_Z_LOOK:g} while it can still grow) are "
        "added before a p-value is called; a close "
        f"one doubles its resamples up to {MAX_RESAMPLES:,}, and one still that close there is "
        "borderline and leaves its claim not resolved), and Holm's procedure over "
        f"the claim's differences decides each side at family-wise level {LEVEL:g}. A claim "
        "holds where every difference is decided on the claimed side, "
        "does not hold where one is decided on the other side, and is not resolved "
        "otherwise; a claim without its rows is not tested. Numbers are differences "
        "`value [low, high]` (95 % percentile interval), `vs` a threshold other than 0 "
        f'(−{MARGIN:g}, the non-inferiority margin, for claims worded "at least as well"), '
        "and `p`, the Holm-adjusted p-value of the claimed side. Defaults are the model's "
        "(docs/model.md); none was changed to make a claim hold.\n\n"
        + report.table(table, "claims")
    )
    return table


METRIC_NAMES = {"mean": "mean", "p1": "P1", "ce": "CE"}


def missing_policies(frame: pd.DataFrame, policies: Sequence[str], where: str) -> str | None:
    """What is missing for a claim on ``policies`` in ``frame`` (``where`` names the rows),
    or None when every policy has rows.
    """
    if frame.empty:
        return f"no rows {where}"
    present = set(frame["policy"])
    absent = [p for p in dict.fromkeys(policies) if p not in present]
    if absent:
        return f"no rows of {', '.join(absent)} {where}"
    return None


def difference(
    frame: pd.DataFrame,
    a: str,
    b: str,
    metric: str,
    beta: float,
    sign: int = 1,
    what: str | None = None,
    threshold: float = 0.0,
    seed: int = 0,
) -> Evidence:
    """metric(a) − metric(b) on the grids both ran, with its paired bootstrap (``seed``)."""
    values = aligned(frame, [a, b])
    if len(values) == 0:
        raise ValueError(f"no common grids of {a} and {b}")
    contrast = linear_contrast(values, [1.0, -1.0], metric, beta, n_boot=CLAIM_RESAMPLES, seed=seed)
    name = what or f"{label(a)} − {label(b)} {METRIC_NAMES[metric]}"
    return Evidence(name, contrast, sign, threshold)


def across_regimes(
    frame: pd.DataFrame,
    terms: Sequence[tuple[float, float, float, str]],
    metric: str,
    beta: float,
    what: str,
    sign: int = 1,
    seed: int = 0,
) -> Evidence | None:
    """Σ weight·metric(policy in regime) over ``terms`` = (weight, k, σ, policy), on grid
    numbers every term ran (the same base seed), with a paired interval; None without rows.
    """
    columns = []
    for _, k, sigma, policy in terms:
        sub = regime(frame, k, sigma)
        sub = sub[sub["policy"] == policy]
        keys = [c for c in ("seed", "sensor", "terrain", "grid") if c in sub]
        columns.append(sub.set_index(keys)["landing_value"].rename(f"{k}|{sigma}|{policy}"))
    if any(c.empty for c in columns):
        return None
    table = pd.concat(columns, axis=1, join="inner")
    table = table.loc[:, ~table.columns.duplicated()]
    if table.empty:
        return None
    index = {name: n for n, name in enumerate(table.columns)}
    weights = np.zeros(len(index))
    for (weight, *_), column in zip(terms, columns, strict=True):
        weights[index[str(column.name)]] += weight
    contrast = linear_contrast(
        table.to_numpy(dtype=np.float64), weights, metric, beta, CLAIM_RESAMPLES, seed
    )
    return Evidence(what, contrast, sign)


def coinciding(frame: pd.DataFrame, policies: Sequence[str]) -> list[list[str]]:
    """``policies`` in groups that landed alike: a policy joins the first group whose first
    member's landing values agree with its own (within TIE_TOLERANCE) on at least
    :data:`COINCIDE` of their common grids. Order is kept; a policy without rows is alone.
    """
    groups: list[list[str]] = []
    for policy in dict.fromkeys(policies):
        for group in groups:
            both = aligned(frame, [group[0], policy])
            if len(both) and np.mean(np.abs(both[:, 0] - both[:, 1]) <= TIE_TOLERANCE) >= COINCIDE:
                group.append(policy)
                break
        else:
            groups.append([policy])
    return groups


def coincidence_note(frame: pd.DataFrame, groups: Sequence[Sequence[str]]) -> str:
    """``Max σ expl and CVaR 0.25 expl coincide (the same landing value on 200 of 200 grids;
    counted once, as Max σ expl)`` for every group of two or more, "" if none.
    """
    notes = []
    for group in groups:
        if len(group) < 2:
            continue
        both = aligned(frame, list(group))
        same = int(np.sum(np.all(np.abs(both - both[:, :1]) <= TIE_TOLERANCE, axis=1)))
        names = " and ".join(label(p) for p in group)
        notes.append(
            f"{names} coincide (the same landing value on {same} of {len(both)} grids; "
            f"counted once, as {label(group[0])})"
        )
    return "; ".join(notes)


def same_policy(policy: str, params: Params) -> PolicySpec:
    """The spec of ``policy`` with every setting that equals the problem's dropped, so the
    tuning sweeps' ``entropic-max:beta=0.5`` or ``mean:explore:lambda-explore=0.03`` is the
    evaluated ``entropic-max`` or ``mean:explore`` (the same policy, model §8).
    """
    spec = PolicySpec.parse(policy)
    lam = spec.lambda_explore
    return spec.with_(
        alpha=None if spec.alpha == params.alpha else spec.alpha,
        beta=None if spec.beta == params.beta else spec.beta,
        lambda_explore=None if lam == params.lambda_explore else lam,
    )


def as_evaluated(tuning: pd.DataFrame, evaluated: Sequence[str], params: Params) -> pd.DataFrame:
    """The tuning rows of the policies in ``evaluated``, each renamed to its evaluated key
    (:func:`same_policy`); rows of other policies are dropped.
    """
    wanted = {same_policy(c, params): c for c in evaluated}
    keys = {p: wanted.get(same_policy(str(p), params)) for p in tuning["policy"].unique()}
    return tuning.assign(policy=tuning["policy"].map(keys)).dropna(subset=["policy"])
