"""``rosrun navstrat_sim export_world IN OUT.xml``: a world as a fastsim settings XML + PBM pair.

Every wall (box, thick segment, polygon, bitmap box) is rasterised from its
outline: a pixel is an obstacle if its centre is inside a wall. The PBM is
written beside the XML with the same stem; ``load_world(OUT.xml)`` reads the
pair back to the same free space at the pixels' centres.
"""

from __future__ import annotations

import argparse
import sys

from navstrat_sim.world.fastsim_xml import export_fastsim
from navstrat_sim.world import WorldError, load_world


DESCRIPTION = __doc__.split('\n\n')[0]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('world', help='the world to export: .yaml, .xml or .pbm, or a built-in name (entonnoir)')
    parser.add_argument('output', help='the fastsim settings file to write (.xml); the .pbm goes beside it')
    parser.add_argument('--pixels', type=int, default=None,
                        help='map width in pixels, a multiple of 8 (default: the field width rounded up to one, '
                             '1 unit per pixel for a 600 field)')


def run(args, prog: str = 'export_world') -> int:
    """Exports ``args.world``; 0, or 1 after one line naming the problem (``navstrat export-world`` runs this too)."""
    try:
        world = load_world(args.world)
        xml_path, pbm_path = export_fastsim(world, args.output, args.pixels)
    except WorldError as err:
        print(f'{prog}: {err}', file=sys.stderr)
        return 1
    print(f'{prog}: wrote {xml_path} and {pbm_path}')
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='export_world', description=DESCRIPTION)
    add_arguments(parser)
    return run(parser.parse_args(argv))


if __name__ == '__main__':
    raise SystemExit(main())
