"""The paper's own published numbers, read from its LaTeX source (model §8).

:data:`COMPUTE_TIME_TEX` and :data:`GAP_TEX` are the paper's tables ``tab:compute_time`` and
``tab:gap_to_upperbounds`` copied verbatim (one long caption line wrapped);
:func:`compute_time` and :func:`gap` parse them, so the report can print the paper's number
beside the one measured here.
"""

from __future__ import annotations

import re

import pandas as pd

COMPUTE_TIME_TEX = r"""\begin{table}
\centering
\caption{Mean and Median compute time per step for the risk-averse strategies and MCTS baselines.}
\label{tab:compute_time}
\begin{tabular}{@{}lrr@{}}
\toprule
Policy & Mean (ms) & Median (ms) \\
\midrule
\textbf{Risk aware:} & &  \\
Max $\sigma$ & 1.38 & 0.48 \\
CVaR $\alpha \; 0.80$ & 0.06 & 0.03 \\
Max $\sigma$ expl & 0.95 & 0.41 \\
CVaR $\alpha \; 0.25$ expl & 0.04 & 0.03 \\
\midrule
\textbf{MCTS:} & & \\
Mean & 30.69 & 11.74 \\
CVaR $\alpha \; 0.80$ & 31.41 & 13.15 \\
Max $\sigma$ & 30.94 & 13.53 \\
Oracle & 32.69 & 13.37 \\
Blackbox & 31.59 & 13.59 \\
\bottomrule
\end{tabular}
\end{table}"""

GAP_TEX = r"""\begin{table}
\centering
\caption{Gap between the CE-selected best heuristic and two high-information references. For each
$(k,\sigma_{\text{noise}})$ regime, the risk-averse strategy with the highest certainty-equivalent
(CE) is used. Entries report $(\text{Reference}-\text{Best})$ for Mean, P1, and CE; smaller is
closer to the high-information reference.}
\label{tab:gap_to_upperbounds}
\setlength{\tabcolsep}{2.5pt}
\renewcommand{\arraystretch}{1.1}
\begin{tabular}{@{}r r p{1.8cm} rrr rrr@{}}
\toprule
$k$ & $\sigma_{\text{noise}}$ & Best (by CE) &
\multicolumn{3}{c}{MCTS Oracle} & \multicolumn{3}{c}{MCTS Blackbox} \\
\cmidrule{4-6}\cmidrule{7-9}
 &  &  & Mean & P1 & CE & Mean & P1 & CE \\
\midrule
0  & 0.5 & Max $\sigma$ Expl              & 0.181 & 0.398 & 0.196 & 0.059 & 0.276 & 0.067 \\
4  & 0.5 & Max $\sigma$ Expl              & 0.230 & 0.514 & 0.253 & 0.105  & 0.372 & 0.120 \\
15 & 0.5 & Max $\sigma$ Expl              & 0.312 & 0.676 & 0.348 & 0.177  & 0.516 & 0.202 \\
\midrule
0  & 2.0 & C-wise $\sigma$ Expl            & 1.36  & 1.98  & 1.50  & 0.334  & 0.698 & 0.392 \\
4  & 2.0 & CVaR $\alpha\;0.25$ Expl        & 1.75  & 2.66  & 2.00  & 0.637  & 1.15  & 0.778 \\
15 & 2.0 & C-wise $\sigma$ Expl            & 2.66  & 5.00  & 3.22  & 1.38   & 3.16  & 1.79 \\
\midrule
0  & 5.0 & Max $\sigma$                    & 3.31  & 2.44  & 3.30  & 0.053 & -0.317 & 0.033 \\
4  & 5.0 & C-wise $\sigma$ Expl            & 5.19  & 5.01  & 5.66  & 1.16   & 1.79  & 1.51 \\
15 & 5.0 & CVaR $\alpha\;0.25$ Expl        & 8.02  & 9.10  & 9.55  & 3.27   & 4.96  & 4.58 \\
\bottomrule
\end{tabular}
\end{table}"""

#: The paper's row names in ``tab:compute_time`` → this package's policy keys.
_COMPUTE_KEYS = {
    ("Risk aware", "Max $\\sigma$"): "entropic-max",
    ("Risk aware", "CVaR $\\alpha \\; 0.80$"): "cvar:alpha=0.8",
    ("Risk aware", "Max $\\sigma$ expl"): "entropic-max:explore",
    ("Risk aware", "CVaR $\\alpha \\; 0.25$ expl"): "cvar:explore:alpha=0.25",
    ("MCTS", "Mean"): "mcts-mean",
    ("MCTS", "CVaR $\\alpha \\; 0.80$"): "mcts-cvar:alpha=0.8",
    ("MCTS", "Max $\\sigma$"): "mcts-entropic-max",
    ("MCTS", "Oracle"): "mcts-oracle",
    ("MCTS", "Blackbox"): "mcts-blackbox",
}
#: The paper's "Best (by CE)" names in ``tab:gap_to_upperbounds`` → policy keys.
_GAP_KEYS = {
    "Max $\\sigma$ Expl": "entropic-max:explore",
    "Max $\\sigma$": "entropic-max",
    "C-wise $\\sigma$ Expl": "entropic-cell:explore",
    "CVaR $\\alpha\\;0.25$ Expl": "cvar:explore:alpha=0.25",
}


def _body(tex: str) -> list[str]:
    """The data lines of a tabular: after the header's rule, before the bottom rule."""
    inner = tex.split("\\midrule", 1)[1].split("\\bottomrule", 1)[0]
    return [line.strip() for line in inner.splitlines() if line.strip()]


def compute_time() -> pd.DataFrame:
    """The paper's compute-time table: policy key, mean and median ms per decision."""
    out = []
    group = ""
    for line in _body(COMPUTE_TIME_TEX):
        if line.startswith("\\midrule"):
            continue
        cells = [c.strip() for c in line.rstrip("\\").strip().rstrip("\\").split("&")]
        heading = re.match(r"\\textbf{(.+?):?}", cells[0])
        if heading:
            group = heading.group(1).rstrip(":")
            continue
        key = _COMPUTE_KEYS[(group, cells[0])]
        out.append({"policy": key, "paper mean ms": float(cells[1]),
                    "paper median ms": float(cells[2])})  # fmt: skip
    return pd.DataFrame(out)


def gap() -> pd.DataFrame:
    """The paper's gap table: per (k, σ_noise), its best policy and the six gaps."""
    names = ["Oracle mean", "Oracle P1", "Oracle CE", "Blackbox mean", "Blackbox P1",
             "Blackbox CE"]  # fmt: skip
    out = []
    for line in _body(GAP_TEX):
        if line.startswith("\\midrule"):
            continue
        cells = [c.strip() for c in line.rstrip("\\").strip().rstrip("\\").split("&")]
        row: dict[str, object] = {
            "k": float(cells[0]),
            "sigma_noise": float(cells[1]),
            "paper best": _GAP_KEYS[cells[2]],
        }
        row.update({n: float(v) for n, v in zip(names, cells[3:], strict=True)})
        out.append(row)
    return pd.DataFrame(out)
