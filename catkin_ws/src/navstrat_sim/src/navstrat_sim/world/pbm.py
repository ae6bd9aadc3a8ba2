"""fastsim bitmaps (PBM): read, parse, write, rasterise, and their obstacle pixels as boxes and convex pieces.

Binary ``P4`` only, optional comment lines in the header, square, width a multiple of 8, bits most
significant first, 1 = obstacle. Scale ``size / width`` world units per pixel; pixel column i, row j covers
[i, i+1) x [j, j+1) times the scale, rows *not* flipped, so fastsim's numbers (start, goal, the original
scripts' teleport pose and goal test) carry over unchanged.

Obstacle pixels become axis-aligned boxes (runs of a row, stacked over the rows where the same run repeats):
the simulator uses the same boxes for contacts and for laser rays. They are also grouped into a few convex
pieces (:func:`bitmap_pieces`), each the hull of a stack of runs that hugs its pixels: the simulator's
wall-proximity query asks about those instead of hundreds of boxes. A leaf of the world package: it needs
only the model.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import NamedTuple, Sequence

import numpy as np

from navstrat_sim.world.model import Box, Outline, WorldError

PBM_MAGIC = b'P4'
MAX_PIXELS = 8192  # pixels on a side of a grid that walls are drawn on (pixel_size): a bigger one is a typo
# A convex piece's hull may cover this much more than its own pixels, per row of it (in pixels): about one
# pixel beside the pixels on each side, as the hull of a drawn diagonal line's staircase does.
PIECE_SLACK = 2.0
# Runs of a row this many pixels apart or less count as one for the pieces (a dithered edge's holes, which no
# robot passes through, do not cut a wall into one piece per row); the boxes keep every pixel as it is.
PIECE_GAP = 1


class Bitmap(NamedTuple):
    """A PBM image: ``pixels[row, column]`` True where there is an obstacle."""

    width: int
    height: int
    pixels: np.ndarray


def parse_pbm(data: bytes, source: str) -> Bitmap:
    """Decodes a binary PBM (P4); every problem is one :class:`WorldError` line naming ``source``."""
    if data[:2] != PBM_MAGIC:
        hint = ' (an ASCII PBM: convert it to binary, e.g. with `pnmtopnm`)' if data[:2] == b'P1' else ''
        msg = f'{source}: not a binary PBM: starts with {data[:2]!r}, expected {PBM_MAGIC!r}{hint}'
        raise WorldError(msg)
    pos, numbers = 2, []
    while len(numbers) < 2:
        while pos < len(data) and data[pos:pos + 1].isspace():
            pos += 1
        if data[pos:pos + 1] == b'#':  # a comment runs to the end of its line
            end = data.find(b'\n', pos)
            pos = len(data) if end < 0 else end + 1
            continue
        start = pos
        while pos < len(data) and data[pos:pos + 1].isdigit():
            pos += 1
        if start == pos:
            got = data[pos:pos + 10]
            msg = f'{source}: malformed PBM header: expected the {("width", "height")[len(numbers)]}, got {got!r}'
            raise WorldError(msg)
        numbers.append(int(data[start:pos]))
    width, height = numbers
    if pos >= len(data) or not data[pos:pos + 1].isspace():
        msg = f'{source}: malformed PBM header: no whitespace after the height'
        raise WorldError(msg)
    pos += 1  # exactly one whitespace byte, then the raster
    if width == 0 or width != height:
        msg = f'{source}: the map must be square (fastsim maps are), got {width} x {height} pixels'
        raise WorldError(msg)
    if width % 8:
        msg = f'{source}: the map width ({width} pixels) must be a multiple of 8, as libfastsim reads it'
        raise WorldError(msg)
    size = width * height // 8
    raster = data[pos:pos + size]
    if len(raster) < size:
        msg = f'{source}: truncated PBM: {len(raster)} of {size} data bytes'
        raise WorldError(msg)
    pixels = np.unpackbits(np.frombuffer(raster, np.uint8)).reshape(height, width).astype(bool)
    return Bitmap(width, height, pixels)


def read_pbm(path: str | Path) -> Bitmap:
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as err:
        msg = f'cannot read map {path}: {err.strerror or err}'
        raise WorldError(msg) from err
    return parse_pbm(data, str(path))


def pbm_bytes(pixels: np.ndarray, comment: str = '') -> bytes:
    """A binary PBM of the boolean ``pixels[row, column]`` (width a multiple of 8)."""
    height, width = pixels.shape
    header = b'P4\n' + (f'# {comment}\n'.encode() if comment else b'') + f'{width} {height}\n'.encode()
    return header + np.packbits(pixels.astype(bool), axis=1).tobytes()


def _row_runs(pixels: np.ndarray) -> list[list[tuple[int, int]]]:
    """Each row's runs of obstacle pixels: (first column, end column), left to right."""
    padded = np.zeros(pixels.shape[1] + 2, np.int8)
    runs = []
    for row in pixels:
        padded[1:-1] = row
        edges = np.flatnonzero(np.diff(padded)).tolist()
        runs.append(list(zip(edges[::2], edges[1::2])))
    return runs


def bitmap_boxes(image: Bitmap, scale: float) -> list[Box]:
    """Obstacle pixels as boxes: each row's runs, stacked over the rows where the same run repeats.

    Covers exactly the obstacle pixels (no pixel lost, none added); rows
    are not flipped (row j is y in [j, j+1) * scale).
    """
    boxes: list[tuple[int, int, int, int]] = []
    open_runs: dict[tuple[int, int], int] = {}  # (first column, end column) -> first row
    for row, runs in enumerate([*_row_runs(image.pixels), []]):
        current = set(runs)
        for run in [r for r in open_runs if r not in current]:
            boxes.append((run[0], open_runs.pop(run), run[1], row))
        for run in runs:
            open_runs.setdefault(run, row)
    boxes.sort(key=lambda b: (b[1], b[0]))
    return [Box(i0 * scale, j0 * scale, i1 * scale, j1 * scale) for i0, j0, i1, j1 in boxes]


def bitmap_pieces(image: Bitmap, scale: float) -> list[Outline]:
    """Convex outlines (counter-clockwise, world units) that together cover every obstacle pixel.

    The runs (those at most ``PIECE_GAP`` apart joined) are linked into
    stacks, one run per row, a run continuing the one below it when each is
    the other's only overlapping run; a stack is
    cut where the convex hull of its runs would cover more than
    ``PIECE_SLACK`` pixels per row beyond them (a bend, a junction, a
    widening), so every piece hugs its pixels. A drawn line, arm or border
    is one piece or a few, where its boxes are one per row.
    """
    stacks: list[list[tuple[int, int, int]]] = []  # (row, first column, end column)
    below: dict[tuple[int, int], int] = {}  # a run of the row below -> its stack
    previous: list[tuple[int, int]] = []
    for row, runs in enumerate(_row_runs(image.pixels)):
        runs = _joined(runs)
        ups, downs = _overlaps(previous, runs), _overlaps(runs, previous)
        current = {}
        for run, under in zip(runs, downs):
            if len(under) == 1 and len(ups[under[0]]) == 1:
                stack = below[previous[under[0]]]
            else:
                stack = len(stacks)
                stacks.append([])
            stacks[stack].append((row, *run))
            current[run] = stack
        below, previous = current, runs
    pieces = []
    for stack in stacks:
        piece = None
        for row, first, end in stack:
            grown = piece.grown(row, first, end) if piece is not None else None
            if grown is None:
                if piece is not None:
                    pieces.append(piece.outline(scale))
                grown = _Piece([(first, row), (first, row + 1)], [(end, row), (end, row + 1)], end - first, 1)
            piece = grown
        pieces.append(piece.outline(scale))
    return pieces


def _joined(runs: list[tuple[int, int]]) -> list[tuple[int, int]]:
    """The runs with the gaps of at most PIECE_GAP pixels between them filled."""
    out: list[tuple[int, int]] = []
    for first, end in runs:
        if out and first - out[-1][1] <= PIECE_GAP:
            out[-1] = (out[-1][0], end)
        else:
            out.append((first, end))
    return out


def _overlaps(runs: list[tuple[int, int]], others: list[tuple[int, int]]) -> list[list[int]]:
    """For each run, the indices of the ``others`` (both sorted, disjoint) that share a column with it."""
    out, k = [], 0
    for first, end in runs:
        while k < len(others) and others[k][1] <= first:
            k += 1
        j, hits = k, []
        while j < len(others) and others[j][0] < end:
            hits.append(j)
            j += 1
        out.append(hits)
    return out


def _cross(o: tuple[int, int], a: tuple[int, int], b: tuple[int, int]) -> int:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


class _Piece(NamedTuple):
    """A convex piece of consecutive rows' runs: its hull as a left and a right chain of pixel corners, bottom up."""

    left: list[tuple[int, int]]
    right: list[tuple[int, int]]
    covered: int  # pixels of its runs
    rows: int

    def grown(self, row: int, first: int, end: int) -> _Piece | None:
        """This piece with the run of the next row added, or None if its hull would no longer hug its runs."""
        left, right = _chain_add(self.left, (first, row), (first, row + 1), -1), \
            _chain_add(self.right, (end, row), (end, row + 1), 1)
        piece = _Piece(left, right, self.covered + end - first, self.rows + 1)
        if _area(piece.corners()) - piece.covered > PIECE_SLACK * piece.rows:
            return None
        return piece

    def corners(self) -> list[tuple[int, int]]:
        """The hull, counter-clockwise: up the right chain, down the left."""
        return self.right + self.left[::-1]

    def outline(self, scale: float) -> Outline:
        return tuple((x * scale, y * scale) for x, y in self.corners())


def _chain_add(chain: list[tuple[int, int]], bottom: tuple[int, int], top: tuple[int, int],
               side: int) -> list[tuple[int, int]]:
    """A hull chain (side -1: the left one, 1: the right one) with a row's two corners added (a new list)."""
    chain = list(chain)
    for point in (bottom, top):
        if chain[-1][1] == point[1]:  # the same height as the chain's top: keep the one farther out
            if (point[0] - chain[-1][0]) * side <= 0:
                continue
            chain.pop()
        while len(chain) >= 2 and _cross(chain[-2], chain[-1], point) * side <= 0:
            chain.pop()
        chain.append(point)
    return chain


def _area(outline: list[tuple[int, int]]) -> float:
    n = len(outline)
    return sum(outline[i][0] * outline[(i + 1) % n][1] - outline[(i + 1) % n][0] * outline[i][1] for i in range(n)) / 2


def check_start_pixel(image: Bitmap, size: float, start: tuple[float, float], source: str) -> None:
    """A start on an obstacle pixel cannot be a start pose (the simulator also checks the whole disc)."""
    scale = size / image.width
    col = min(int(start[0] / scale), image.width - 1)
    row = min(int(start[1] / scale), image.height - 1)
    if image.pixels[row, col]:
        msg = (f'{source}: no free cell at the start pose ({start[0]:g}, {start[1]:g}): '
               f'pixel column {col}, row {row} is an obstacle')
        raise WorldError(msg)


def rasterise(outlines: Sequence[Sequence[tuple[float, float]]], scale: float, shape: tuple[int, int]) -> np.ndarray:
    """``shape`` (rows, columns) booleans [row, column] of ``scale``-unit pixels: True where the pixel's centre is
    inside or on an outline."""
    rows, columns = shape
    image = np.zeros(shape, bool)
    for outline in outlines:
        xs, ys = [p[0] for p in outline], [p[1] for p in outline]
        # only the pixels whose centres can fall inside the outline's bounding box
        c0, c1 = max(0, math.floor(min(xs) / scale - 0.5)), min(columns, math.ceil(max(xs) / scale + 0.5))
        r0, r1 = max(0, math.floor(min(ys) / scale - 0.5)), min(rows, math.ceil(max(ys) / scale + 0.5))
        if c0 >= c1 or r0 >= r1:
            continue
        cx = (np.arange(c0, c1) + 0.5)[None, :] * scale
        cy = (np.arange(r0, r1) + 0.5)[:, None] * scale
        inside = np.ones((r1 - r0, c1 - c0), bool)
        for i in range(len(outline)):
            (ax, ay), (bx, by) = outline[i], outline[(i + 1) % len(outline)]
            inside &= (bx - ax) * (cy - ay) - (by - ay) * (cx - ax) >= 0
        image[r0:r1, c0:c1] |= inside
    return image
