"""Grid geometry and motion of model §1 and §5 against plain-loop references."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from touchdown.grid import (
    ACTIONS,
    DOWN,
    LEFT,
    NONE,
    RIGHT,
    UP,
    is_lateral,
    l1_distance,
    move,
    reachable_mask,
    step_toward,
    step_toward_table,
    step_toward_window,
)

SHAPES = [(1, 1), (1, 5), (4, 1), (2, 2), (3, 4), (5, 5), (6, 3)]


def test_action_order():
    assert ACTIONS == ("up", "down", "left", "right", "none")
    assert (UP, DOWN, LEFT, RIGHT, NONE) == (0, 1, 2, 3, 4)
    assert [is_lateral(a) for a in range(5)] == [True, True, True, True, False]


def test_move_directions():
    shape = (5, 5)
    assert move((2, 2), UP, shape) == (1, 2)
    assert move((2, 2), DOWN, shape) == (3, 2)
    assert move((2, 2), LEFT, shape) == (2, 1)
    assert move((2, 2), RIGHT, shape) == (2, 3)
    assert move((2, 2), NONE, shape) == (2, 2)


def test_move_saturates_at_every_edge():
    shape = (3, 4)
    assert move((0, 1), UP, shape) == (0, 1)
    assert move((2, 1), DOWN, shape) == (2, 1)
    assert move((1, 0), LEFT, shape) == (1, 0)
    assert move((1, 3), RIGHT, shape) == (1, 3)
    assert move((0, 0), UP, shape) == (0, 0) and move((0, 0), LEFT, shape) == (0, 0)


@pytest.mark.parametrize("shape", SHAPES)
def test_move_against_brute_force(shape, brute):
    for cell in itertools.product(range(shape[0]), range(shape[1])):
        for a in range(5):
            assert move(cell, a, shape) == brute.move(cell, a, shape)


@pytest.mark.parametrize("shape", SHAPES)
def test_step_toward_against_brute_force(shape, brute):
    cells = list(itertools.product(range(shape[0]), range(shape[1])))
    for cell in cells:
        table = step_toward_table(cell, shape)
        for target in cells:
            expected = brute.step_toward(cell, target, shape)
            assert step_toward(cell, target, shape) == expected, (cell, target)
            assert table[target] == expected


def test_step_toward_ties_go_to_the_first_action():
    shape = (7, 7)
    # Diagonal target: up (i−1) and left (j−1) tie; up comes first.
    assert step_toward((3, 3), (1, 1), shape) == UP
    assert step_toward((3, 3), (5, 5), shape) == DOWN
    assert step_toward((3, 3), (1, 5), shape) == UP
    assert step_toward((3, 3), (5, 1), shape) == DOWN
    assert step_toward((3, 3), (3, 0), shape) == LEFT
    assert step_toward((3, 3), (3, 6), shape) == RIGHT
    assert step_toward((3, 3), (3, 3), shape) == NONE


def test_none_wins_every_tie_it_is_part_of():
    # On the target at an edge a saturated move stays put and ties 'none' at distance 0:
    # model §5 gives the tie to 'none', so the lander holds without paying c_move.
    shape = (4, 5)
    for cell in [(0, 2), (3, 2), (2, 0), (1, 4), (0, 0), (3, 4), (1, 2)]:
        assert step_toward(cell, cell, shape) == NONE, cell
        assert step_toward_table(cell, shape)[cell] == NONE, cell
    # 1x1 grid: every move saturates and ties 'none'.
    assert step_toward((0, 0), (0, 0), (1, 1)) == NONE
    # Off the target a saturated move never ties the best move: the edge changes nothing.
    assert step_toward((0, 2), (2, 2), shape) == DOWN
    assert step_toward((0, 0), (0, 3), shape) == RIGHT


@pytest.mark.parametrize("shape", SHAPES)
def test_l1_distance_and_reachable_against_brute_force(shape, brute):
    cells = list(itertools.product(range(shape[0]), range(shape[1])))
    for cell in cells:
        d = l1_distance(cell, shape)
        for c in cells:
            assert d[c] == brute.l1(cell, c)
        for z in range(0, 6):
            expected = np.array(
                [[brute.l1(cell, (i, j)) <= z for j in range(shape[1])] for i in range(shape[0])]
            )
            np.testing.assert_array_equal(reachable_mask(cell, z, shape), expected)


def test_step_toward_window_is_the_table_on_every_window():
    rng = np.random.default_rng(3)
    for _ in range(40):
        shape = (int(rng.integers(1, 9)), int(rng.integers(1, 9)))
        cell = (int(rng.integers(0, shape[0])), int(rng.integers(0, shape[1])))
        r0, r1 = sorted(int(v) for v in rng.integers(0, shape[0] + 1, 2))
        c0, c1 = sorted(int(v) for v in rng.integers(0, shape[1] + 1, 2))
        rows, cols = slice(r0, r1), slice(c0, c1)
        np.testing.assert_array_equal(
            step_toward_window(cell, rows, cols), step_toward_table(cell, shape)[rows, cols]
        )
        for target in itertools.product(range(shape[0]), range(shape[1])):
            assert step_toward(cell, target, shape) == step_toward_table(cell, shape)[target]
