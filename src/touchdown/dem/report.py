"""Report product (h): the paper's question on physical (``lunar``) terrain (model §8).

A product is a function from stored episode rows to tables, a figure and claims. This one
reads the rows of the studies whose ``terrain`` is not ``smooth``: per (k, sensor, policy)
the §7 metrics; a figure of mean, P1 and CE per policy; how far the refinement of those
terrains is from model §2's white Gaussian noise (histogram of the standardised refinement
against N(0, 1), skewness, excess kurtosis, Kolmogorov–Smirnov distance, and the spatial
autocorrelation at lags 1…5 cells, where white noise has 0), from terrains regenerated from
the rows' seeds (cheap: no episode is re-run). The claims re-tested there, with paired
intervals, are :mod:`touchdown.experiments.report.physical`'s.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from scipy import stats  # noqa: E402

from touchdown.files import atomic_write  # noqa: E402
from touchdown.metrics import HAZARD_TAU_DEM, summarize  # noqa: E402
from touchdown.params import Params  # noqa: E402
from touchdown.policies import PolicySpec  # noqa: E402
from touchdown.terrain import make_terrain, parse_terrain_label  # noqa: E402

#: Lags (cells) of the refinement's autocorrelation.
LAGS = (1, 2, 3, 4, 5)
#: At most this many grids per seed are regenerated for the refinement statistics.
MAX_TERRAINS = 100


def autocorrelation(field: np.ndarray, lags: tuple[int, ...] = LAGS) -> np.ndarray:
    """Sample autocorrelation of a 2-D field at each lag, averaged over the row and column
    directions (Pearson correlation of the field with itself shifted by the lag).
    """
    out = []
    for lag in lags:
        a = np.concatenate([field[:-lag, :].ravel(), field[:, :-lag].ravel()])
        b = np.concatenate([field[lag:, :].ravel(), field[:, lag:].ravel()])
        out.append(float(np.corrcoef(a, b)[0, 1]))
    return np.array(out)


def refinement_statistics(
    episodes: pd.DataFrame, params: Params, terrain_params: Mapping[str, Any] | None = None
) -> tuple[pd.DataFrame, np.ndarray]:
    """Regenerate the rows' physical terrains and measure their refinement.

    Each row's ``terrain`` label names its generator and parameters
    (:func:`touchdown.terrain.parse_terrain_label`); ``terrain_params`` are the parameters of
    rows labelled by the bare generator name (rows stored before labels carried them).

    Returns:
        One row per terrain (seed, grid, std, skewness, excess kurtosis, KS distance to the
        normal of the same std, autocorrelation at each lag), and every standardised
        refinement value pooled (for the histogram).

    """
    records = []
    pooled = []
    keys = episodes[["terrain", "seed", "grid"]].drop_duplicates().sort_values(["seed", "grid"])
    for (name, seed), group in keys.groupby(["terrain", "seed"], sort=True):
        generator, options = parse_terrain_label(str(name))
        options = options or dict(terrain_params or {})
        for grid in group["grid"].to_numpy()[:MAX_TERRAINS]:
            land = make_terrain(params, int(seed), int(grid), generator=generator, **options)
            r = land.refinement
            std = float(r.std())
            z = (r - r.mean()) / std if std > 0 else np.zeros_like(r)
            pooled.append(z.ravel())
            row: dict[str, Any] = {
                "terrain": name,
                "seed": int(seed),
                "grid": int(grid),
                "std": std,
                "skewness": float(stats.skew(z.ravel())),
                "excess_kurtosis": float(stats.kurtosis(z.ravel())),
                "ks_distance": float(stats.kstest(z.ravel(), "norm").statistic),
            }
            for lag, value in zip(LAGS, autocorrelation(r), strict=True):
                row[f"acf_{lag}"] = value
            records.append(row)
    return pd.DataFrame(records), np.concatenate(pooled) if pooled else np.zeros(0)


def physical_table(episodes: pd.DataFrame, beta: float) -> pd.DataFrame:
    """Per (k, sensor, policy): grids, mean σ_noise used, and the §7 mean, P1, CE; per
    terrain too when the rows hold more than one (a generator under other parameters).
    """
    by = ["k", "sensor", "policy"] if "sensor" in episodes else ["k", "policy"]
    if "terrain" in episodes and episodes["terrain"].nunique() > 1:
        by.insert(0, "terrain")
    out = []
    for keys, group in episodes.groupby(by, sort=False):
        row = dict(zip(by, keys if isinstance(keys, tuple) else (keys,), strict=True))
        s = summarize(group["landing_value"].to_numpy(), beta, tau=HAZARD_TAU_DEM)
        row.update(
            label=PolicySpec.parse(str(row["policy"])).label,
            grids=int(group["grid"].nunique()),
            sigma_noise=float(group["sigma_noise"].mean()),
            mean=s.mean,
            mean_lo=s.mean_lo,
            mean_hi=s.mean_hi,
            P1=s.p1,
            P1_lo=s.p1_lo,
            P1_hi=s.p1_hi,
            CE=s.ce,
            CE_lo=s.ce_lo,
            CE_hi=s.ce_hi,
            hazard_rate=s.hazard_rate,
            hazard_rate_lo=s.hazard_rate_lo,
            hazard_rate_hi=s.hazard_rate_hi,
        )
        out.append(row)
    return pd.DataFrame(out)


def _save_table(frame: pd.DataFrame, out_dir: Path, name: str) -> str:
    tables = out_dir / "tables"
    tables.mkdir(parents=True, exist_ok=True)
    integral = [c for c in frame.columns if pd.api.types.is_integer_dtype(frame[c])]
    shown = frame.astype(dict.fromkeys(integral, object)) if integral else frame
    markdown = shown.to_markdown(index=False, floatfmt=".3f")  # integers stay integers
    atomic_write(tables / f"{name}.md", lambda p: p.write_text(markdown + "\n"))
    atomic_write(tables / f"{name}.csv", lambda p: frame.to_csv(p, index=False))
    return markdown + f"\n\n(Also as [CSV](tables/{name}.csv).)"


def _save_figure(fig: plt.Figure, out_dir: Path, name: str) -> str:
    (out_dir / "figures").mkdir(parents=True, exist_ok=True)
    for ext in ("png", "pdf"):
        atomic_write(
            out_dir / "figures" / f"{name}.{ext}",
            functools.partial(fig.savefig, dpi=130, format=ext),
        )
    plt.close(fig)
    return f"![{name}](figures/{name}.png)"


def _figure(table: pd.DataFrame, refinement: pd.DataFrame, pooled: np.ndarray) -> plt.Figure:
    """Mean, P1 and CE per policy, one panel per (k, sensor) on a shared scale, two panels
    per row; below them the refinement's histogram and autocorrelation.
    """
    names = [c for c in ("terrain", "k", "sensor") if c in table]
    groups = list(table.groupby(names, sort=False))
    ncols = 2
    nrows = (len(groups) + ncols - 1) // ncols + 1
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(7.5 * ncols, 4.6 * nrows), layout="constrained", squeeze=False
    )
    values = table[[f"{m}{end}" for m in ("mean", "P1", "CE") for end in ("", "_lo", "_hi")]]
    values = values.to_numpy()
    lo, hi = float(np.min(values)), float(np.max(values))
    pad = 0.05 * (hi - lo + 1e-9)
    for n, (keys, group) in enumerate(groups):
        ax = axes[n // ncols, n % ncols]
        x = np.arange(len(group))
        for offset, metric, colour in (
            (-0.27, "mean", "C0"),
            (0.0, "P1", "C3"),
            (0.27, "CE", "C2"),
        ):
            value = group[metric].to_numpy(dtype=float)
            err = np.vstack(
                [value - group[f"{metric}_lo"].to_numpy(), group[f"{metric}_hi"].to_numpy() - value]
            )
            ax.bar(x + offset, value, width=0.26, label=metric, color=colour)
            ax.errorbar(x + offset, value, yerr=err, fmt="none", ecolor="0.15", capsize=2, lw=0.8)
        ax.set_xticks(x, group["label"], rotation=45, ha="right", fontsize=8)
        keys = keys if isinstance(keys, tuple) else (keys,)
        ax.set_title(
            "lunar terrain: "
            + ", ".join(
                f"{n} = {v:g}" if isinstance(v, float) else f"{n} = {v}"
                for n, v in zip(names, keys, strict=False)
            ),
            fontsize=10,
        )
        ax.set_ylim(min(lo - pad, 0.0), hi + pad)
        ax.axhline(0, color="0.3", lw=0.8)
        ax.set_ylabel("landing value (95 % bootstrap intervals)")
        ax.grid(axis="y", alpha=0.3)
        ax.legend(fontsize=8, ncol=3, loc="lower left")
    for n in range(len(groups), (nrows - 1) * ncols):
        axes[n // ncols, n % ncols].axis("off")
    ax = axes[-1, 0]
    if pooled.size:
        ax.hist(pooled, bins=80, density=True, color="0.6", label="standardised refinement")
        grid = np.linspace(-5, 5, 400)
        ax.plot(grid, stats.norm.pdf(grid), "k-", label="N(0, 1) (model §2)")
        ax.set_yscale("log")
        ax.set_ylim(1e-4, None)
        ax.set_xlabel("refinement / its std")
        ax.set_ylabel("density")
        ax.legend(fontsize=8)
    ax.set_title("refinement vs white Gaussian noise", fontsize=10)
    ax = axes[-1, 1]
    if len(refinement):
        acf = refinement[[f"acf_{lag}" for lag in LAGS]].to_numpy()
        ax.errorbar(
            LAGS, acf.mean(axis=0), yerr=acf.std(axis=0), marker="o", capsize=3,
            label="lunar refinement (mean ± sd over terrains)",
        )  # fmt: skip
        ax.axhline(0, color="k", lw=0.8, label="white noise (model §2)")
        ax.set_xticks(LAGS)
        ax.set_xlabel("lag (cells)")
        ax.set_ylabel("autocorrelation")
        ax.legend(fontsize=8)
    ax.set_title("spatial autocorrelation of the refinement", fontsize=10)
    return fig


def physical_product(
    episodes: pd.DataFrame,
    out_dir: str | Path,
    params: Params,
    terrain_params: Mapping[str, Any] | None = None,
) -> str:
    """The tables, figure and refinement statistics of product (h) from stored rows (module
    docstring); its claims are :mod:`touchdown.experiments.report.physical`'s.

    Args:
        episodes: Episode rows; those with ``terrain`` other than ``smooth`` are used.
        out_dir: Where ``tables/`` and ``figures/`` are written.
        params: The experiment's parameters (grid size, β) to regenerate terrains with.
        terrain_params: The parameters of rows labelled by a bare generator name
            (:func:`refinement_statistics`).

    Returns:
        The Markdown section.

    """
    out_dir = Path(out_dir)
    if "terrain" not in episodes:
        return "## (h) Physical terrain\n\nNo physical-terrain rows were run.\n"
    rows = episodes[episodes["terrain"] != "smooth"]
    if rows.empty:
        return "## (h) Physical terrain\n\nNo physical-terrain rows were run.\n"
    table = physical_table(rows, params.beta)
    refinement, pooled = refinement_statistics(rows, params, terrain_params)
    acf = refinement[[f"acf_{lag}" for lag in LAGS]].mean()
    white = 2.0 / np.sqrt(2 * params.rows * params.cols)
    summary = pd.DataFrame(
        [
            {
                "terrains": len(refinement),
                "std (σ_noise) mean": refinement["std"].mean(),
                "std min": refinement["std"].min(),
                "std max": refinement["std"].max(),
                "skewness": refinement["skewness"].mean(),
                "excess kurtosis": refinement["excess_kurtosis"].mean(),
                "KS distance": refinement["ks_distance"].mean(),
                **{f"acf lag {lag}": acf[f"acf_{lag}"] for lag in LAGS},
            }
        ]
    )
    shown = table.drop(columns=["policy"])
    text = [
        "## (h) Physical terrain: lunar DEMs with craters and rocks",
        "",
        "Landing value from slope and roughness under the pad; prior from the orbital view "
        f"of the same DEM. {rows['grid'].nunique()} grids per regime; σ_noise is each "
        "terrain's refinement std.",
        "",
        _save_table(shown, out_dir, "physical"),
        "",
        _save_figure(_figure(table, refinement, pooled), out_dir, "physical"),
        "",
        "### How far the refinement is from model §2's white Gaussian noise",
        "",
        _save_table(summary, out_dir, "physical_refinement"),
        "",
        f"White Gaussian noise has skewness 0, excess kurtosis 0, autocorrelation 0 at every "
        f"lag (±{white:.3f} at two standard errors on one {params.rows}x{params.cols} grid).",
        "",
    ]
    return "\n".join(text)
