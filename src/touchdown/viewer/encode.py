"""Compact encodings of the arrays a viewer page embeds, and their exact decoders.

Maps go into the page as base64 of little-endian float32 (``<f4``) or uint32 bytes. A stack
of maps that changes a little from frame to frame (the belief changes only inside a look's
footprint, model §3) is stored as its first frame and, for every later frame, the cells that
changed and their new values. :func:`decode_frames` is the Python twin of the page's
decoder (``viewer.js``), used by the tests to hold the two to the same bytes.
"""

from __future__ import annotations

import base64
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray


def b64(values: NDArray[Any], dtype: str) -> str:
    """``values`` flattened row-major, cast to ``dtype`` (``<f4``, ``<u4``, ``u1``), base64."""
    return base64.b64encode(np.ascontiguousarray(values, dtype=dtype).tobytes()).decode("ascii")


def unb64(text: str, dtype: str) -> NDArray[Any]:
    """The array :func:`b64` wrote (flat)."""
    return np.frombuffer(base64.b64decode(text), dtype=dtype)


def encode_frames(frames: Sequence[NDArray[np.float64]]) -> dict[str, Any]:
    """A stack of T same-shape maps as ``{"first", "idx", "val", "ptr"}``.

    ``first`` is frame 0 (float32); frame t > 0 is frame t − 1 with the cells
    ``idx[ptr[t - 1]:ptr[t]]`` (row-major flat indices) set to ``val[...]``: exactly the
    cells whose float32 value changed. NaN counts as equal to NaN.
    """
    stack = np.asarray(np.stack([np.asarray(f) for f in frames]), dtype=np.float32)
    flat = stack.reshape(stack.shape[0], -1)
    idx: list[NDArray[np.int64]] = []
    val: list[NDArray[np.float32]] = []
    ptr = [0]
    for t in range(1, flat.shape[0]):
        before, now = flat[t - 1], flat[t]
        changed = np.flatnonzero((before != now) & ~(np.isnan(before) & np.isnan(now)))
        idx.append(changed)
        val.append(now[changed])
        ptr.append(ptr[-1] + len(changed))
    cat_idx = np.concatenate(idx) if idx else np.zeros(0, dtype=np.int64)
    cat_val = np.concatenate(val) if val else np.zeros(0, dtype=np.float32)
    return {
        "first": b64(flat[0], "<f4"),
        "idx": b64(cat_idx, "<u4"),
        "val": b64(cat_val, "<f4"),
        "ptr": ptr,
    }


def decode_frames(encoded: dict[str, Any], cells: int) -> NDArray[np.float32]:
    """The ``[T, cells]`` float32 stack :func:`encode_frames` encoded."""
    first = unb64(encoded["first"], "<f4")
    idx = unb64(encoded["idx"], "<u4")
    val = unb64(encoded["val"], "<f4")
    ptr = encoded["ptr"]
    out = np.empty((len(ptr), cells), dtype=np.float32)
    out[0] = first
    for t in range(1, len(ptr)):
        out[t] = out[t - 1]
        out[t, idx[ptr[t - 1] : ptr[t]]] = val[ptr[t - 1] : ptr[t]]
    return out


def encode_masks(masks: Sequence[NDArray[np.bool_]]) -> dict[str, Any]:
    """A stack of boolean maps as runs of true cells along rows: ``{"spans", "ptr"}``.

    ``spans`` holds triples (i, j_start, j_stop) (uint32, stop exclusive, row-major order);
    frame t's runs are triples ``ptr[t]:ptr[t + 1]``. A footprint (a disc clipped by the grid,
    §3) is one run per row, so a frame costs a few dozen numbers, not one per cell.
    """
    runs: list[NDArray[np.int64]] = []
    ptr = [0]
    for mask in masks:
        m = np.asarray(mask, dtype=bool)
        edges = np.diff(np.pad(m, ((0, 0), (1, 1))).astype(np.int8), axis=1)
        starts = np.argwhere(edges == 1)  # row-major: each run's start pairs with its stop
        stops = np.argwhere(edges == -1)
        runs.append(np.column_stack([starts[:, 0], starts[:, 1], stops[:, 1]]))
        ptr.append(ptr[-1] + len(starts))
    spans = np.concatenate(runs) if runs else np.zeros((0, 3), dtype=np.int64)
    return {"spans": b64(spans, "<u4"), "ptr": ptr}


def decode_masks(encoded: dict[str, Any], shape: tuple[int, int]) -> NDArray[np.bool_]:
    """The ``[T, rows, cols]`` stack :func:`encode_masks` encoded."""
    spans = unb64(encoded["spans"], "<u4").reshape(-1, 3)
    ptr = encoded["ptr"]
    out = np.zeros((len(ptr) - 1, *shape), dtype=bool)
    for t in range(len(ptr) - 1):
        for i, lo, hi in spans[ptr[t] : ptr[t + 1]]:
            out[t, i, lo:hi] = True
    return out
