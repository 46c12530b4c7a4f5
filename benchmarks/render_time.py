"""Time per frame of the environment's ``render()`` (numpy + PIL, ``touchdown.frames``) next
to the Matplotlib frame of ``touchdown.render.frame_rgb`` that it replaced.

Every decision of ``--episodes`` episodes (the ``none`` action) is rendered; prints mean,
median and max milliseconds per frame and the frame size, per grid size.
Run: ``.venv/bin/python benchmarks/render_time.py``.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from touchdown.env import SiteSelectionEnv
from touchdown.render import frame_rgb


def frames_ms(env: SiteSelectionEnv, episodes: int, matplotlib: bool) -> tuple[np.ndarray, tuple]:
    """Milliseconds of every frame of ``episodes`` episodes, after one untimed frame."""
    times: list[float] = []
    shape: tuple = ()
    env.reset(seed=0)
    env.render()  # warm: colour tables, fonts
    for episode in range(episodes):
        env.reset(seed=episode)
        done = False
        while True:
            t0 = time.perf_counter()
            if matplotlib:
                image = frame_rgb(
                    env.belief, env.terrain, env.episode_params, env.path, env.altitude
                )
            else:
                image = env.render()
            times.append((time.perf_counter() - t0) * 1e3)
            shape = image.shape
            if done:
                break
            _, _, done, _, _ = env.step(4)
    return np.asarray(times), shape


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--episodes", type=int, default=2)
    parser.add_argument("--sizes", type=int, nargs="+", default=[30, 60, 100])
    parser.add_argument("--matplotlib-episodes", type=int, default=1)
    args = parser.parse_args()
    print(f"{platform.processor() or platform.machine()}, load average {os.getloadavg()}")
    print(f"{'renderer':<22} {'grid':>7} {'frames':>6} {'mean ms':>8} {'median':>8} {'max':>8}"
          f"  frame")  # fmt: skip
    for size in args.sizes:
        env = SiteSelectionEnv(render_mode="rgb_array", rows=size, cols=size)
        for name, mpl, episodes in (
            ("env.render (PIL)", False, args.episodes),
            ("frame_rgb (matplotlib)", True, args.matplotlib_episodes),
        ):
            ms, shape = frames_ms(env, episodes, mpl)
            print(
                f"{name:<22} {size:>3}x{size:<3} {len(ms):>6} {ms.mean():8.2f} "
                f"{np.median(ms):8.2f} {ms.max():8.2f}  {shape[1]}x{shape[0]}"
            )


if __name__ == "__main__":
    main()
