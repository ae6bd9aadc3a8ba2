"""fastsim bitmaps (PBM): read, parse, write, rasterise, and their obstacle pixels as boxes.

Binary ``P4`` only, optional comment lines in the header, square, width a multiple of 8, bits most
significant first, 1 = obstacle. Scale ``size / width`` world units per pixel; pixel column i, row j covers
[i, i+1) x [j, j+1) times the scale, rows *not* flipped, so fastsim's numbers (start, goal, the original
scripts' teleport pose and goal test) carry over unchanged.

Obstacle pixels become axis-aligned boxes (runs of a row, stacked over the rows where the same run repeats):
the simulator uses the same boxes for contacts and for laser rays. A leaf of the world package: it needs
only the model's :class:`~.model.Box` and :class:`~.model.WorldError`.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import NamedTuple, Sequence

import numpy as np

from navstrat_sim.world.model import Box, WorldError

PBM_MAGIC = b'P4'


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


def bitmap_boxes(image: Bitmap, scale: float) -> list[Box]:
    """Obstacle pixels as boxes: each row's runs, stacked over the rows where the same run repeats.

    Covers exactly the obstacle pixels (no pixel lost, none added); rows
    are not flipped (row j is y in [j, j+1) * scale).
    """
    pixels = image.pixels
    boxes: list[tuple[int, int, int, int]] = []
    open_runs: dict[tuple[int, int], int] = {}  # (first column, end column) -> first row
    padded = np.zeros(pixels.shape[1] + 2, np.int8)
    for row in range(pixels.shape[0] + 1):
        runs = set()
        if row < pixels.shape[0]:
            padded[1:-1] = pixels[row]
            edges = np.flatnonzero(np.diff(padded))
            runs = set(zip(edges[::2].tolist(), edges[1::2].tolist()))
        for run in [r for r in open_runs if r not in runs]:
            boxes.append((run[0], open_runs.pop(run), run[1], row))
        for run in runs:
            open_runs.setdefault(run, row)
    boxes.sort(key=lambda b: (b[1], b[0]))
    return [Box(i0 * scale, j0 * scale, i1 * scale, j1 * scale) for i0, j0, i1, j1 in boxes]


def check_start_pixel(image: Bitmap, size: float, start: tuple[float, float], source: str) -> None:
    """A start on an obstacle pixel cannot be a start pose (the simulator also checks the whole disc)."""
    scale = size / image.width
    col = min(int(start[0] / scale), image.width - 1)
    row = min(int(start[1] / scale), image.height - 1)
    if image.pixels[row, col]:
        msg = (f'{source}: no free cell at the start pose ({start[0]:g}, {start[1]:g}): '
               f'pixel column {col}, row {row} is an obstacle')
        raise WorldError(msg)


def rasterise(outlines: Sequence[Sequence[tuple[float, float]]], size: float, pixels: int) -> np.ndarray:
    """``pixels`` x ``pixels`` booleans [row, column]: True where the pixel's centre is inside or on an outline."""
    scale = size / pixels
    image = np.zeros((pixels, pixels), bool)
    for outline in outlines:
        xs, ys = [p[0] for p in outline], [p[1] for p in outline]
        # only the pixels whose centres can fall inside the outline's bounding box
        c0, c1 = max(0, math.floor(min(xs) / scale - 0.5)), min(pixels, math.ceil(max(xs) / scale + 0.5))
        r0, r1 = max(0, math.floor(min(ys) / scale - 0.5)), min(pixels, math.ceil(max(ys) / scale + 0.5))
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
