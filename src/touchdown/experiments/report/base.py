"""What every report product shares: the output writer, the stored rows, regimes and order.

A product (model §8) is a function ``product(report, rows)`` of the stored rows only: it adds
Markdown sections, tables and figures to ``report`` and returns the claims it declares
(:class:`~touchdown.experiments.report.claims.ClaimResult`), if any.
"""

from __future__ import annotations

import functools
import json
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from touchdown.errors import TouchdownError  # noqa: E402
from touchdown.files import atomic_write  # noqa: E402
from touchdown.metrics import certainty_equivalent, p1  # noqa: E402
from touchdown.params import Params  # noqa: E402
from touchdown.plots import is_reference  # noqa: E402
from touchdown.policies import (  # noqa: E402
    DEPLOYABLE_POLICIES,
    HEURISTIC_POLICIES,
    PAPER_POLICIES,
    PolicySpec,
)
from touchdown.results import WORLD, once_per_world, with_defaults  # noqa: E402

#: The paper's headline regime (k, σ_noise).
HEADLINE = (15.0, 5.0)
#: The regimes of the paper's gap table.
GAP_REGIMES = [(k, s) for k in (0.0, 4.0, 15.0) for s in (0.5, 2.0, 5.0)]
#: The paper's figure order: 8 heuristics, 5 MCTS, then the exact oracle.
PAPER_ORDER = PAPER_POLICIES
#: The paper's eight heuristics.
PAPER_HEURISTICS = HEURISTIC_POLICIES
#: The mean-targeting baselines; every other heuristic of the paper is risk-averse.
MEAN_POLICIES = ("mean", "mean:explore")
#: The sensor and terrain of the paper's model (products (a)–(f) read these rows).
PAPER_SENSOR = "designed"
PAPER_TERRAIN = "smooth"
#: Paired-bootstrap resamples behind every claim's interval.
CLAIM_BOOT = 1000


#: A paragraph that only says its rows are absent: ``Missing: …`` or ``Leak: missing (…).``
_MISSING = re.compile(
    r"^(?:Missing: (?P<why>.+)|(?P<what>[^\n:]{1,60}): missing \((?P<why2>.+)\)\.?)$", re.S
)


@dataclass
class Report:
    """Accumulates Markdown sections and writes figures and tables under ``out``.

    A section without its rows is not printed: a product says so with :meth:`missing` (or
    with a ``Missing: …`` paragraph, which :meth:`add` takes out), and the report lists every
    such section once, at its end (:attr:`omitted`). While :attr:`demote` is set, headings are
    one level deeper (the paper's products under a heading that says they compare with it).
    """

    out: Path
    beta: float
    sections: list[str] = field(default_factory=list)
    #: (section, why it is left out), in the order met.
    omitted: list[tuple[str, str]] = field(default_factory=list)
    #: Levels added to every heading of the blocks being added.
    demote: int = 0
    _heading: str = field(default="", repr=False)

    def figure(self, fig: plt.Figure, name: str) -> str:
        """Save ``fig`` as PNG and PDF; return the Markdown image line."""
        (self.out / "figures").mkdir(parents=True, exist_ok=True)
        for ext in ("png", "pdf"):
            atomic_write(
                self.out / "figures" / f"{name}.{ext}",
                functools.partial(fig.savefig, dpi=130, format=ext),
            )
        plt.close(fig)
        return f"![{name}](figures/{name}.png)"

    def table(self, frame: pd.DataFrame, name: str, floatfmt: str = ".3f") -> str:
        """Save ``frame`` as Markdown, CSV and LaTeX; return the Markdown text."""
        tables = self.out / "tables"
        tables.mkdir(parents=True, exist_ok=True)
        markdown = markdown_table(frame, floatfmt)
        atomic_write(tables / f"{name}.md", lambda p: p.write_text(markdown + "\n"))
        atomic_write(tables / f"{name}.csv", lambda p: frame.to_csv(p, index=False))
        latex = frame.to_latex(index=False, float_format=lambda v: format(v, floatfmt))
        atomic_write(tables / f"{name}.tex", lambda p: p.write_text(latex))
        return markdown + f"\n\n(Also as [CSV](tables/{name}.csv) and [LaTeX](tables/{name}.tex).)"

    def missing(self, section: str, why: str) -> None:
        """Leave ``section`` out, to be listed once at the end with ``why``."""
        self.omitted.append((section.lstrip("# ").strip(), why.strip().rstrip(".")))

    def add(self, text: str) -> None:
        """Append a Markdown block; paragraphs that only say their rows are missing are taken
        out (and listed at the end), and a block left with nothing but its headings is
        dropped.
        """
        kept: list[str] = []
        heading = self._heading
        dropped = False
        for paragraph in text.split("\n\n"):
            if paragraph.startswith("#"):
                heading = paragraph.splitlines()[0].lstrip("# ")
                self._heading = heading
            match = _MISSING.match(paragraph.strip())
            if match is None:
                kept.append(paragraph)
                continue
            dropped = True
            what = match.group("what")
            if what:
                section = f"{heading}: {what.lower()}" if heading else what
            else:
                section = heading or "a section"
            self.missing(section, match.group("why") or match.group("why2"))
        if dropped and all(p.startswith("#") or not p.strip() for p in kept):
            return
        block = "\n\n".join(kept)
        if self.demote:
            block = re.sub(r"^(#+) ", lambda m: "#" * self.demote + m.group(0), block, flags=re.M)
        self.sections.append(block)

    def omitted_section(self) -> str | None:
        """The closing list of what is left out, or None if nothing is."""
        if not self.omitted:
            return None
        items = "\n".join(f"- {section}: {why}." for section, why in dict.fromkeys(self.omitted))
        return "## Not in this report\n\nLeft out for want of their rows (or as asked):\n\n" + items


def markdown_table(frame: pd.DataFrame, floatfmt: str = ".3f") -> str:
    """``frame`` as a Markdown table: floats at ``floatfmt``, integers as integers (a frame
    of numbers alone would otherwise print ``100`` as ``100.000``), NaN as an empty cell.
    """
    shown = frame.astype(object).where(frame.notna(), None)  # ints stay ints, NaN is None
    return str(shown.to_markdown(index=False, floatfmt=floatfmt, missingval=""))


def dedupe(frame: pd.DataFrame) -> pd.DataFrame:
    """One copy of each (world, policy): the first study that ran it."""
    return once_per_world(frame)


@dataclass(frozen=True)
class Rows:
    """The stored rows a product reads.

    Attributes:
        out: The experiment folder.
        manifest: ``OUT/experiment.json``.
        beta: The metric's β (model §7).
        all: Every row, every sensor and terrain (deduplicated evaluation rows and tuning
            rows), for products that choose their own.
        raw: Every stored row as read, duplicates included (e.g. the calibration copy of a
            study's first grids).
        evals: Evaluation rows of :attr:`sensor` on :attr:`terrain`, one per (world, policy).
        tuning: Tuning rows of :attr:`sensor` on :attr:`terrain`.
        sensor: The sensor the paper's products read.
        terrain: The terrain the paper's products read.

    """

    out: Path
    manifest: dict[str, Any]
    beta: float
    all: pd.DataFrame
    raw: pd.DataFrame
    evals: pd.DataFrame
    tuning: pd.DataFrame
    sensor: str = PAPER_SENSOR
    terrain: str = PAPER_TERRAIN
    #: Seed of the paired bootstrap behind the claims' verdicts (model §8).
    seed: int = 0
    #: Results computed once per Rows and shared by a product and its claims.
    cache: dict[str, Any] = field(default_factory=dict, compare=False, repr=False)

    @classmethod
    def from_frame(
        cls,
        frame: pd.DataFrame,
        beta: float,
        out: Path | None = None,
        manifest: dict[str, Any] | None = None,
        sensor: str = PAPER_SENSOR,
        terrain: str = PAPER_TERRAIN,
        seed: int = 0,
    ) -> Rows:
        """Split stored rows into the evaluation and tuning rows of one sensor and terrain
        (``seed``: the claims' bootstrap seed).
        """
        frame = with_defaults(frame)
        evals_all = dedupe(frame[frame["role"] == "eval"])
        everything = pd.concat([evals_all, frame[frame["role"] != "eval"]], ignore_index=True)
        mine = (everything["sensor"] == sensor) & (everything["terrain"] == terrain)
        return cls(
            out=out or Path("."),
            manifest=manifest or {},
            beta=beta,
            all=everything,
            raw=frame,
            evals=everything[mine & (everything["role"] == "eval")],
            tuning=everything[mine & (everything["role"] == "tuning")],
            sensor=sensor,
            terrain=terrain,
            seed=seed,
        )

    def for_sensor(self, sensor: str) -> Rows:
        """The same rows seen through another sensor's evaluation and tuning rows."""
        mine = (self.all["sensor"] == sensor) & (self.all["terrain"] == self.terrain)
        return replace(
            self,
            evals=self.all[mine & (self.all["role"] == "eval")],
            tuning=self.all[mine & (self.all["role"] == "tuning")],
            sensor=sensor,
            cache={},
        )

    def regime(self, k: float, sigma: float, tuning: bool = False) -> pd.DataFrame:
        """Rows of one regime (evaluation rows unless ``tuning``)."""
        return regime(self.tuning if tuning else self.evals, k, sigma)

    @property
    def params(self) -> Params:
        """The experiment's problem (the model's defaults where the manifest has none)."""
        return Params.from_dict(self.manifest.get("params", {}))

    @property
    def sensors(self) -> list[str]:
        """Every sensor with rows, in first-seen order."""
        return list(dict.fromkeys(self.all["sensor"]))


def regime(frame: pd.DataFrame, k: float, sigma: float) -> pd.DataFrame:
    """Rows of regime (k, σ_noise)."""
    return frame[(frame["k"] == k) & (frame["sigma_noise"] == sigma)]


def regimes(frame: pd.DataFrame) -> list[tuple[float, float]]:
    """Every (k, σ_noise) of ``frame``, sorted."""
    pairs = frame[["k", "sigma_noise"]].drop_duplicates().itertuples(index=False)
    return sorted((float(k), float(s)) for k, s in pairs)


def aligned(
    frame: pd.DataFrame, policies: Sequence[str], column: str = "landing_value"
) -> np.ndarray:
    """``[n_grids, len(policies)]`` values of ``column`` on the worlds every policy ran
    (rows aligned by grid, model §2), for paired bootstraps. Empty if a policy is absent.
    """
    world = [c for c in WORLD if c in frame]
    sub = frame[frame["policy"].isin(list(policies))]
    if sub.empty or sub["policy"].nunique() < len(set(policies)):
        return np.empty((0, len(policies)))
    sub = sub.drop_duplicates([*world, "policy"])
    table = sub.set_index([*world, "policy"])[column].unstack("policy")
    return table[list(policies)].dropna().to_numpy(dtype=np.float64)


def ordered(table: pd.DataFrame) -> pd.DataFrame:
    """Rows in the paper's figure order; other one-step policies follow the eight heuristics,
    other MCTS policies the MCTS block.
    """
    rank = {key: float(n) for n, key in enumerate(PAPER_ORDER)}

    def position(policy: str) -> float:
        if policy in rank:
            return rank[policy]
        return 10.5 if policy.startswith("mcts") else 7.5

    order = table["policy"].map(position)
    return table.assign(_o=order).sort_values("_o", kind="stable").drop(columns="_o")


def metrics(values: np.ndarray, beta: float) -> tuple[float, float, float]:
    """(mean, P1, CE) of landing values (model §7)."""
    return float(np.mean(values)), p1(values), float(certainty_equivalent(values, beta))


def per_policy(frame: pd.DataFrame, beta: float) -> dict[str, tuple[float, float, float]]:
    """(mean, P1, CE) of every policy of ``frame``."""
    return {
        policy: metrics(group["landing_value"].to_numpy(), beta)
        for policy, group in frame.groupby("policy", sort=False)
    }


#: Lander policies that are not closed-form heuristics although they read only the belief:
#: the deployable belief-space planners (§12) and the learned baselines (product (j)).
NOT_HEURISTICS = (*DEPLOYABLE_POLICIES, "learned", "searched")


def is_heuristic(policy: str) -> bool:
    """A closed-form policy of the lander (not MCTS, not a reference, not a diagnostic, not a
    deployable planner or a learned baseline).
    """
    name = policy.split(":")[0]
    return not (
        is_reference(policy)
        or name.startswith("mcts")
        or name.startswith("decode")
        or name in NOT_HEURISTICS
    )


def label(policy: str) -> str:
    """The paper's name of a policy key."""
    return PolicySpec.parse(policy).label


def fmt(value: float | None) -> str:
    """A number for a sentence, ``n/a`` if absent."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "n/a"
    return f"{value:.3f}"


def regime_text(k: float, sigma: float) -> str:
    """``(k, σ) = (15, 5)``."""
    return f"(k, σ) = ({k:g}, {sigma:g})"


def read_manifest(out: Path) -> dict[str, Any]:
    """``OUT/experiment.json``; a folder without one is refused in one line."""
    path = out / "experiment.json"
    if not path.is_file():
        raise TouchdownError(
            f"{out} has no experiment.json (not a folder written by touchdown run)"
        )
    return dict(json.loads(path.read_text()))


def seeds_text(frame: pd.DataFrame) -> str:
    """``seed 1`` or ``seeds 0, 1``: the base seeds of ``frame``'s grids."""
    seeds = sorted({int(s) for s in frame["seed"]})
    return ("seed " if len(seeds) == 1 else "seeds ") + ", ".join(str(s) for s in seeds)


def values_text(values: Sequence[float], name: str) -> str:
    """``σ_noise = 5`` or ``σ_noise ∈ {2, 5}``."""
    items = sorted(set(values))
    if len(items) == 1:
        return f"{name} = {items[0]:g}"
    return f"{name} ∈ {{" + ", ".join(f"{v:g}" for v in items) + "}"
