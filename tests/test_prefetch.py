"""Coarse bounds priced ahead of the fine search on a second thread (anisonav.search.astar.prefetch).

The helper may price any subset of the cells, in any order and at any time: the search must
return the same bits whatever it priced, and what it prices must be the bound itself.
"""
from __future__ import annotations

from contextlib import contextmanager

import numpy as np
import pytest
from test_coarse import free_cells, road_map, road_specs
from test_engine_oracles import legend_yaml

from anisonav import Planner, compile_field, parse_legend
from anisonav.search.astar import corridor as corridor_module
from anisonav.search.astar import prefetch
from anisonav.search.astar.bounded import bucket_queue, fast_arcs, run_bounded
from anisonav.search.astar.coarse import build_grid, coarse_bound
from anisonav.search.astar.corridor import bounded_search
from anisonav.search.costs.arcs import variant


def road_setting(seed, shape=(48, 53), gain=False):
    rng = np.random.default_rng(seed)
    labels = road_map(rng, shape, spacing=int(rng.integers(9, 14)))
    field = compile_field(labels, parse_legend(legend_yaml(road_specs(rng, gain))))
    planner = Planner(field, neighbourhood=16, relax=False, refine=False)
    start, goal = free_cells(labels, rng, 2)
    grid = build_grid(field, planner.tables, planner.potential, k=8)
    return field, planner, grid, start, goal


def test_fill_bounds_prices_each_cell_as_the_bound_does():
    """Every cell of the blocks asked for gets ``cell_bound``'s very value; cells already priced
    (non-zero) and cells of other blocks are left alone."""
    field, planner, grid, start, goal = road_setting(3)
    back = coarse_bound(grid, [goal])
    rows, cols = field.shape
    want = back.field().ravel()
    dh = np.zeros((rows * cols, 2))
    dh[7, 1] = -5.0  # "priced already"
    nbc = grid.blocks[1]
    blocks = np.array([0, 3, nbc + 1, grid.rho.size - 1], dtype=np.int64)
    priced = prefetch.fill_bounds(*back.args(), rows, cols, blocks, 0, blocks.size, dh)
    inside = np.zeros((rows, cols), bool)
    for b in blocks:
        bi, bj = divmod(int(b), nbc)
        inside[bi * grid.k:(bi + 1) * grid.k, bj * grid.k:(bj + 1) * grid.k] = True
    inside = inside.ravel()
    assert dh[7, 1] == -5.0 and inside[7]
    inside[7] = False
    outside = ~inside
    outside[7] = False
    assert priced == inside.sum()
    assert np.array_equal(dh[inside, 1], want[inside])
    assert not dh[outside, 1].any()


def test_block_order_keys_bound_every_cell_of_their_block():
    """Keys ascend, and each is at most ``h_s + h`` at every cell of its block: A* reaches a
    block no earlier than its key (blocks outside ``allowed`` or proven dead left out)."""
    field, planner, grid, start, goal = road_setting(5)
    back, forward = coarse_bound(grid, [goal]), coarse_bound(grid, [start])
    allowed = np.isfinite(grid.rho)
    allowed[0, 0] = False
    blocks, keys = prefetch.block_order(forward, back, allowed)
    assert np.all(np.diff(keys) >= 0) and np.isfinite(keys).all()
    assert 0 not in blocks.tolist() and len(set(blocks.tolist())) == blocks.size
    total = forward.field() + back.field()
    nbc, k = grid.blocks[1], grid.k
    for b, key in zip(blocks.tolist(), keys):
        bi, bj = divmod(b, nbc)
        cells = total[bi * k:(bi + 1) * k, bj * k:(bj + 1) * k]
        assert key <= cells.min() * (1 + 1e-12) + 1e-12


class _Synchronous(prefetch.BoundPrefetch):
    """Prices the given blocks (or writes ``value`` into them) before the search starts: a
    helper far ahead, with no thread, so that each run is the same."""

    def __init__(self, bound, blocks, value=None):
        super().__init__(bound, blocks, np.zeros(len(blocks)))
        self.value = value

    @contextmanager
    def running(self, dh, progress, scale=1.0, state=None, parent=None):
        rows, cols = self._args[-2:]
        if self.value is None:
            self.priced = int(prefetch.fill_bounds(*self._args, self._blocks, 0,
                                                   self._blocks.size, dh))
        else:
            nbc, k = self._args[0].shape[1], self._args[2]
            for b in self._blocks.tolist():
                bi, bj = divmod(b, nbc)
                for r in range(bi * k, min((bi + 1) * k, rows)):
                    dh[r * cols + bj * k:r * cols + min((bj + 1) * k, cols), 1] = self.value
        yield self


@pytest.mark.parametrize("seed", range(4))
def test_the_search_returns_the_same_bits_whatever_the_helper_priced(seed):
    """Distances, parents and cells closed are bit for bit those of the search alone, on both
    queues, whichever blocks the helper priced beforehand (none, a random half, all)."""
    field, planner, grid, start, goal = road_setting(40 + seed, gain=seed % 2 == 1)
    back = coarse_bound(grid, [goal])
    cols = field.shape[1]
    args = (variant(field, planner.tables), planner.arrays, planner.graph.reduction, planner.graph.lower,
            start[0] * cols + start[1], np.array([goal[0] * cols + goal[1]]), back,
            np.isfinite(grid.rho))
    fast = fast_arcs(field, planner.tables, planner.arrays, planner.graph.reduction)
    rng = np.random.default_rng(seed)
    every = np.arange(grid.rho.size, dtype=np.int64)
    for queue in (None, bucket_queue(planner.graph.lower, planner.graph.greatest_arc)):
        alone = run_bounded(*args, queue=queue, fast=fast)
        for blocks in (every[rng.random(every.size) < 0.5], every):
            ahead = _Synchronous(back, blocks)
            helped = run_bounded(*args, queue=queue, fast=fast, ahead=ahead)
            assert ahead.priced > 0
            assert np.array_equal(alone[0], helped[0]) and np.array_equal(alone[1], helped[1])
            assert alone[2] == helped[2]


def test_the_search_trusts_what_the_helper_wrote():
    """The search reads the helper's values (it does not price those cells again): blocks
    marked +inf ("reaches no goal") are never entered, so a goal inside them is unreachable."""
    field, planner, grid, start, goal = road_setting(7)
    back = coarse_bound(grid, [goal])
    cols = field.shape[1]
    goal_block = (goal[0] // grid.k) * grid.blocks[1] + goal[1] // grid.k
    args = (variant(field, planner.tables), planner.arrays, planner.graph.reduction, planner.graph.lower,
            start[0] * cols + start[1], np.array([goal[0] * cols + goal[1]]), back,
            np.isfinite(grid.rho))
    assert np.isfinite(run_bounded(*args)[0][goal[0] * cols + goal[1]])
    assert goal_block != (start[0] // grid.k) * grid.blocks[1] + start[1] // grid.k
    marked = _Synchronous(back, np.array([goal_block], dtype=np.int64), value=np.inf)
    dist, _, _ = run_bounded(*args, ahead=marked)
    assert dist[goal[0] * cols + goal[1]] == np.inf


@pytest.mark.parametrize("seed, shape", [(0, (150, 161)), (1, (150, 161)), (2, (150, 161)),
                                         (3, (640, 650))])
def test_a_real_helper_thread_leaves_the_serial_bits(monkeypatch, seed, shape):
    """With the thread forced on (small maps and one core do without it), the planner's bounded
    search returns the serial search's distances and parents bit for bit, and says how many
    cells the thread priced; on the larger map the search state is the lazily zeroed memory
    whose pages the thread makes resident ahead of the search (engine/astar/prefetch.hpp)."""
    rng = np.random.default_rng(2300 + seed)
    labels = road_map(rng, shape, spacing=int(rng.integers(9, 14)))
    field = compile_field(labels, parse_legend(legend_yaml(road_specs(rng, seed == 2))))
    planner = Planner(field, neighbourhood=32, relax=False, refine=False)
    start, goal = free_cells(labels, rng, 2)
    args = (field, planner.tables, planner.arrays, planner.potential, planner.graph.reduction,
            planner.graph.lower, variant(field, planner.tables), start, [goal])
    monkeypatch.setattr(corridor_module, "SPLIT_CELLS", 10 ** 12)
    serial = bounded_search(*args, greatest=planner.graph.greatest_arc)
    monkeypatch.setattr(corridor_module, "SPLIT_CELLS", 0)
    monkeypatch.setattr(corridor_module, "helper_cores", lambda: True)
    threaded = bounded_search(*args, greatest=planner.graph.greatest_arc)
    assert serial[2].priced_ahead == 0
    assert 0 <= threaded[2].priced_ahead <= field.unit_index.size
    assert np.array_equal(serial[0], threaded[0]) and np.array_equal(serial[1], threaded[1])
    assert serial[2].settled == threaded[2].settled and serial[2].settled > 1000


def test_an_error_on_the_helper_thread_reaches_the_caller():
    """A failure while pricing (here a block the grid does not have, which only the helper
    thread looks at) is raised in the searching thread once the search ends."""
    field, planner, grid, start, goal = road_setting(9)
    back = coarse_bound(grid, [goal])
    cols = field.shape[1]
    blocks = np.append(np.arange(grid.rho.size), grid.rho.size + 5)
    ahead = prefetch.BoundPrefetch(back, blocks, np.zeros(blocks.size))
    with pytest.raises(IndexError, match="outside the grid"):
        run_bounded(variant(field, planner.tables), planner.arrays, planner.graph.reduction,
                    planner.graph.lower, start[0] * cols + start[1],
                    np.array([goal[0] * cols + goal[1]]), back, np.isfinite(grid.rho),
                    ahead=ahead)
