"""LetterWorld maps: random generation, LTL2Action's validity rule, hand-built maps.

A map is a flat ``int64`` array of ``size * size`` cells in row-major order (cell ``i * size + j``
is row ``i``, column ``j``); a cell holds a letter index (into the world's propositions) or
``empty`` (= the number of propositions). The agent always starts on cell 0, which is never a
letter.

Validity (LTL2Action's ``_is_valid_map``): a search from cell 0 that expands only through empty
cells must reach every cell of the torus, i.e. every letter can be reached without stepping on
another letter first. Under 2% of random 7x7 placements of 24 letters pass, so candidates are
drawn and checked in blocks with 64-bit boards (one bit per cell) and numpy, not one by one.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

EMPTY_CHAR = "."
# LTL2Action's four moves, in its action order: up, down, left, right (row i, column j).
MOVES: tuple[tuple[int, int], ...] = ((-1, 0), (1, 0), (0, -1), (0, 1))
MAX_CELLS = 64  # a board is one uint64

_ONE = np.uint64(1)
_MAX_ROUNDS = 200  # blocks per map before giving up (24 letters on 7x7: ~1 block suffices)


class _Boards:
    """Bit masks and the torus neighbour operator for one board size."""

    def __init__(self, size: int) -> None:
        cells = size * size
        if cells > MAX_CELLS:
            raise ValueError(f"LetterWorld maps are at most 8x8 ({MAX_CELLS} cells), got {size}")
        index = np.arange(cells).reshape(size, size)

        def mask(flat: np.ndarray) -> np.uint64:
            return np.uint64(sum(1 << int(c) for c in flat.ravel()))

        self.full = mask(index)
        self.col_first, self.col_last = mask(index[:, 0]), mask(index[:, -1])
        self.row_first = mask(index[0])
        self.not_col_first = self.full & ~self.col_first
        self.not_col_last = self.full & ~self.col_last
        self.origin = _ONE
        self.row = np.uint64(size)
        self.wrap_row = np.uint64(cells - size)
        self.wrap_col = np.uint64(size - 1)

    def neighbours(self, b: np.ndarray) -> np.ndarray:
        """Cells next to any cell of ``b`` on the torus (4-neighbourhood)."""
        down = ((b << self.row) & self.full) | (b >> self.wrap_row)
        up = (b >> self.row) | ((b & self.row_first) << self.wrap_row)
        right = ((b & self.not_col_last) << _ONE) | ((b & self.col_last) >> self.wrap_col)
        left = ((b & self.not_col_first) >> _ONE) | ((b & self.col_first) << self.wrap_col)
        return down | up | right | left

    def valid(self, occupied: np.ndarray) -> np.ndarray:
        """LTL2Action's rule for each board of letter cells in ``occupied`` (uint64[k])."""
        empty = ~occupied & self.full
        # Cheap necessary condition first: every cell but the start needs an empty neighbour.
        ok = ((self.full & ~self.origin) & ~self.neighbours(empty)) == 0
        candidates = np.flatnonzero(ok)
        free = empty[candidates]
        reached = np.full(len(candidates), self.origin, dtype=np.uint64)
        while True:
            grown = reached | self.neighbours(reached & free)
            if np.array_equal(grown, reached):
                break
            reached = grown
        ok[candidates] = reached == self.full
        return ok


_BOARDS: dict[int, _Boards] = {}


def _boards(size: int) -> _Boards:
    if size not in _BOARDS:
        _BOARDS[size] = _Boards(size)
    return _BOARDS[size]


def to_board(grid: np.ndarray, empty: int) -> np.ndarray:
    """uint64 bit boards (bit c set where cell c holds a letter) of maps ``grid[k, cells]``."""
    grid = np.atleast_2d(grid)
    bits = np.zeros((grid.shape[0], MAX_CELLS), dtype=bool)
    bits[:, : grid.shape[1]] = grid != empty
    return np.packbits(bits, axis=1, bitorder="little").view(np.uint64)[:, 0]


def is_valid_map(grid: np.ndarray, size: int, empty: int) -> bool:
    """Whether a flat map passes LTL2Action's reachability rule."""
    return bool(_boards(size).valid(to_board(np.asarray(grid).reshape(1, -1), empty))[0])


class MapSampler:
    """Draws uniformly random valid maps, one independent stream per ``numpy`` generator.

    A stream draws ``block`` candidate placements at a time and queues the valid ones, so the
    maps an env gets depend only on its own generator: a batched world and a single world seeded
    alike see the same maps, however many other envs share the batch.
    """

    def __init__(self, size: int, letters: Sequence[int], empty: int, block: int = 256,
                 coins: bool = True) -> None:
        self.size = size
        self.cells = size * size
        self.letters = np.asarray(letters, dtype=np.int64)
        self.empty = empty
        self.block = block
        if len(self.letters) > self.cells - 1:
            raise ValueError(f"{len(self.letters)} letters do not fit on a {size}x{size} map "
                             "(the start cell stays empty)")
        self._boards = _boards(size)
        # Letters on exactly half the free cells: one coin per cell (``_refill_by_coins``).
        self.coins = coins and 2 * len(self.letters) == self.cells - 1

    def __setstate__(self, state: dict) -> None:
        # Pickled before the coin path existed: keep drawing as it did, so a resumed run goes on
        # with the same map stream.
        state.setdefault("coins", False)
        self.__dict__.update(state)

    def draw(self, rngs: Sequence[np.random.Generator],
             queues: Sequence[list[np.ndarray]]) -> np.ndarray:
        """One new map per (generator, queue) pair, as ``int64[len(rngs), cells]``."""
        need = [i for i, q in enumerate(queues) if not q]
        for _ in range(_MAX_ROUNDS):
            if not need:
                break
            self._refill([rngs[i] for i in need], [queues[i] for i in need])
            need = [i for i in need if not queues[i]]
        else:
            raise ValueError(f"found no valid {self.size}x{self.size} map with "
                             f"{len(self.letters)} letters in {_MAX_ROUNDS * self.block} tries; "
                             "use fewer letters")
        return np.stack([q.pop(0) for q in queues]) if queues else np.empty((0, self.cells),
                                                                            dtype=np.int64)

    def _refill(self, rngs: Sequence[np.random.Generator],
                queues: Sequence[list[np.ndarray]]) -> None:
        if self.coins:
            self._refill_by_coins(rngs, queues)
        else:
            self._refill_by_keys(rngs, queues)

    def _refill_by_keys(self, rngs: Sequence[np.random.Generator],
                        queues: Sequence[list[np.ndarray]]) -> None:
        """Any number of letters: random keys per cell, the ``n`` smallest hold letters."""
        n = len(self.letters)
        # float32 keys are half the cost of float64; a tie at the cut is rejected below, so the
        # occupied set stays exactly uniform.
        keys = np.concatenate([rng.random((self.block, self.cells - 1), dtype=np.float32)
                               for rng in rngs])
        if n == 0:
            occupied = np.zeros(keys.shape, dtype=bool)
        else:
            occupied = keys <= np.partition(keys, n - 1, axis=1)[:, n - 1 : n]
        bits = np.zeros((len(keys), MAX_CELLS), dtype=bool)
        bits[:, 1 : self.cells] = occupied
        boards = np.packbits(bits, axis=1, bitorder="little").view(np.uint64)[:, 0]
        good = self._boards.valid(boards) & (np.count_nonzero(occupied, axis=1) == n)
        for k, queue in enumerate(queues):
            rows = np.flatnonzero(good[k * self.block : (k + 1) * self.block]) + k * self.block
            for r in rows:
                # Letters go to the cells in the order of their keys: a uniform assignment.
                order = np.argsort(keys[r], kind="stable")[:n] + 1
                grid = np.full(self.cells, self.empty, dtype=np.int64)
                grid[order] = self.letters
                queue.append(grid)

    def _refill_by_coins(self, rngs: Sequence[np.random.Generator],
                         queues: Sequence[list[np.ndarray]]) -> None:
        """Letters on exactly half the free cells (LTL2Action's 24 on 7x7): a fair coin per cell
        is one random uint64 per candidate, and those with ``n`` heads are uniform among the
        placements of ``n`` letters. The validity search costs a loop of numpy calls however
        many boards it checks, so each stream draws many candidates at once (~50 maps)."""
        n, free = len(self.letters), self.cells - 1
        raw = [rng.integers(0, 1 << free, size=128 * self.block, dtype=np.uint64)
               for rng in rngs]
        boards = [r[np.bitwise_count(r) == n] << _ONE for r in raw]  # cell 0 (start) stays empty
        ok = self._boards.valid(np.concatenate(boards))
        start = 0
        for rng, queue, mine in zip(rngs, queues, boards, strict=True):
            good = mine[ok[start:start + len(mine)]]
            start += len(mine)
            bits = np.unpackbits(good.view(np.uint8).reshape(-1, 8), axis=1, bitorder="little")
            for cells in bits[:, : self.cells].astype(bool):
                grid = np.full(self.cells, self.empty, dtype=np.int64)
                # A fixed order of the cells with a uniform permutation of the letters.
                grid[cells] = self.letters[rng.permutation(n)]
                queue.append(grid)


def parse_grid(rows: Sequence[str] | str, propositions: Sequence[str]) -> np.ndarray:
    """A hand-built map from text rows (``.`` = empty, a letter = that proposition).

    The rows may be a sequence of strings or one string with one row per line. The map must be
    square and its top-left cell (the start) empty; reachability is not required, so tests and
    demos can build walls of letters.
    """
    if isinstance(rows, str):
        rows = [r for r in (line.strip() for line in rows.splitlines()) if r]
    rows = [r.replace(" ", "") for r in rows]
    size = len(rows)
    if size == 0 or any(len(r) != size for r in rows):
        raise ValueError(f"a map must be square, got rows of lengths {[len(r) for r in rows]}")
    index = {p: i for i, p in enumerate(propositions)}
    empty = len(propositions)
    grid = np.full(size * size, empty, dtype=np.int64)
    for i, row in enumerate(rows):
        for j, ch in enumerate(row):
            if ch == EMPTY_CHAR:
                continue
            if ch not in index:
                raise ValueError(f"map cell ({i}, {j}) holds {ch!r}, which is not one of the "
                                 f"propositions {list(propositions)} (use '.' for empty)")
            grid[i * size + j] = index[ch]
    if grid[0] != empty:
        raise ValueError("the start cell (0, 0) of a map must be empty ('.')")
    return grid


def format_grid(grid: np.ndarray, size: int, propositions: Sequence[str]) -> list[str]:
    """The inverse of :func:`parse_grid`."""
    chars = [*propositions, EMPTY_CHAR]
    return ["".join(chars[c] for c in grid[i * size : (i + 1) * size]) for i in range(size)]
