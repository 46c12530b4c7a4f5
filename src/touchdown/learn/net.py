"""The agent's network: a learned per-cell score, softly maximised over what each move can
still reach (issue 22; docs/environment.md "Training").

A flat multilayer perceptron on the 2·rows·cols + 3 inputs of
:mod:`~touchdown.learn.observation` has to discover for itself that a move is good when it
keeps good cells reachable, and on 30 × 30 grids it does not (measured in
docs/environment.md: CE −3.9 against the heuristics' 7.7 after 1.8 M steps). This network builds
that structure in and learns everything else:

1. **Score map** s = w_μ·μ + w_σ·σ + f(μ, σ, z) per cell, with f a small fully convolutional
   net (two 3 × 3 layers of 8 channels, then 1 × 1, times 0.1) over the scaled μ and σ maps
   and the altitude; f starts at zero and (w_μ, w_σ) at (1, −1.25) in the problem's units,
   i.e. at μ − 1.25σ, about the score of the paper's best exploratory heuristics (model §5)
   — the agent starts there and PPO moves it.
2. **Move values** V_a = τ·log Σ exp(s/τ) over the cells within L1 distance z − 1 of the
   cell the move leads to (the cells still reachable after it, model §5), τ learned.
3. The actor's logits are a linear map of (V_a − max V, z/z0) that starts at g·(V_a − max V);
   the critic is a small MLP on the same features.

Everything is in torch and runs on the observation vector the environment gives, so the
agent is trained, saved and loaded by stable-baselines3 like any other.
"""

from __future__ import annotations

import math
from typing import Any

import torch
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from touchdown.params import Params

#: Row and column steps of the actions in §1's order: up, down, left, right, none.
_DI = (-1, 1, 0, 0, 0)
_DJ = (0, 0, -1, 1, 0)
#: The score the network starts at, in the problem's units: μ − START_SIGMA·σ (model §5).
START_SIGMA = 1.25
#: The learned part's output scale: Adam moves every weight by about the learning rate per
#: step, which unscaled would shift the score map by more than the heuristics' differences.
LEARNED_SCALE = 0.1
#: Starting gain of the actor's logits on the move values (scaled units: 0.1 of v is 1).
START_GAIN = 20.0


class MoveValues(BaseFeaturesExtractor):
    """Observation → (V_a − max_a V_a for the five actions, max_a V_a, z / z0)."""

    ii: torch.Tensor
    jj: torch.Tensor
    di: torch.Tensor
    dj: torch.Tensor

    def __init__(
        self,
        observation_space: spaces.Box,
        rows: int,
        cols: int,
        z0: int,
        sigma_ratio: float = 0.5,
        channels: int = 8,
        tau: float = 0.3,
    ):
        super().__init__(observation_space, features_dim=7)
        self.rows, self.cols, self.z0 = rows, cols, z0
        self.conv = nn.Sequential(
            nn.Conv2d(3, channels, 3, padding=1),
            nn.ReLU(),
            nn.Conv2d(channels, channels, 3, padding=1),
            nn.ReLU(),
            nn.Conv2d(channels, 1, 1),
        )
        last = self.conv[-1]
        assert isinstance(last, nn.Conv2d) and last.bias is not None
        nn.init.zeros_(last.weight)
        nn.init.zeros_(last.bias)
        # the observation scales μ by the prior's half-range and σ by σ_noise (observation.py);
        # sigma_ratio = σ_noise / half-range puts μ − START_SIGMA·σ in the scaled units
        self.skip = nn.Parameter(torch.tensor([1.0, -START_SIGMA * sigma_ratio]))
        self.log_tau = nn.Parameter(torch.tensor(math.log(tau)))
        ii, jj = torch.meshgrid(torch.arange(rows), torch.arange(cols), indexing="ij")
        self.register_buffer("ii", ii.float(), persistent=False)
        self.register_buffer("jj", jj.float(), persistent=False)
        self.register_buffer("di", torch.tensor(_DI, dtype=torch.float32), persistent=False)
        self.register_buffer("dj", torch.tensor(_DJ, dtype=torch.float32), persistent=False)

    def score(self, obs: torch.Tensor) -> torch.Tensor:
        """``[B, rows, cols]`` score map of a batch of scaled observations."""
        n = self.rows * self.cols
        batch = obs.shape[0]
        mu = obs[:, :n].reshape(batch, self.rows, self.cols)
        sigma = obs[:, n : 2 * n].reshape(batch, self.rows, self.cols)
        z = obs[:, 2 * n + 2].reshape(batch, 1, 1).expand(batch, self.rows, self.cols)
        learned = self.conv(torch.stack([mu, sigma, z], dim=1))[:, 0]
        return self.skip[0] * mu + self.skip[1] * sigma + LEARNED_SCALE * learned

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """``[B, 7]`` features of a batch of scaled observations (class docstring)."""
        n = self.rows * self.cols
        s = self.score(obs)
        i = torch.round(obs[:, 2 * n] * max(self.rows - 1, 1))
        j = torch.round(obs[:, 2 * n + 1] * max(self.cols - 1, 1))
        z = torch.round(obs[:, 2 * n + 2] * max(self.z0, 1))
        ni = torch.clamp(i[:, None] + self.di, 0, self.rows - 1)  # [B, 5]
        nj = torch.clamp(j[:, None] + self.dj, 0, self.cols - 1)
        dist = (self.ii - ni[:, :, None, None]).abs() + (self.jj - nj[:, :, None, None]).abs()
        reach = dist <= torch.clamp(z - 1, min=0)[:, None, None, None]  # [B, 5, rows, cols]
        tau = torch.exp(self.log_tau)
        scaled = (s[:, None] / tau).masked_fill(~reach, -math.inf)
        values = tau * torch.logsumexp(scaled.flatten(2), dim=2)  # [B, 5]
        best = values.max(dim=1, keepdim=True).values
        zfrac = obs[:, 2 * n + 2 : 2 * n + 3]
        return torch.cat([values - best, best, zfrac], dim=1)


def policy_kwargs(params: Params) -> dict[str, Any]:
    """stable-baselines3 ``policy_kwargs`` of the move-value network for a problem."""
    rows, cols = params.shape
    half_range = max(abs(params.prior_min), abs(params.prior_max)) or 1.0
    ratio = (params.sigma_noise or 1.0) / half_range
    return {
        "features_extractor_class": MoveValues,
        "features_extractor_kwargs": {
            "rows": rows,
            "cols": cols,
            "z0": params.z0,
            "sigma_ratio": ratio,
        },  # fmt: skip
        "net_arch": {"pi": [], "vf": [64, 64]},
        "ortho_init": False,
        "share_features_extractor": True,
    }


def start_actor(policy: Any) -> None:
    """Set the actor's linear head to g·(V_a − max V): the agent starts by taking the move
    whose reachable cells score best (the bias and the other inputs start at zero).
    """
    head = policy.action_net
    with torch.no_grad():
        head.weight.zero_()
        head.bias.zero_()
        head.weight[:, :5] = START_GAIN * torch.eye(5)
