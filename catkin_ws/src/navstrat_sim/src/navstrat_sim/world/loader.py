"""The one world loader: a path, a built-in name or a loaded world in, a :class:`~.model.World` out.

The format comes from the file's suffix: ``.yaml`` / ``.yml`` (:mod:`.yaml_format`), ``.xml`` (a fastsim
settings file, :mod:`.fastsim_xml`), ``.pbm`` (a bare fastsim bitmap with its YAML beside it). A bare name
such as ``entonnoir`` is a built-in world of :data:`WORLDS_DIR`. Every problem is one
:class:`~.model.WorldError` line naming the file; nothing else is raised for bad input.
"""

from __future__ import annotations

from pathlib import Path

from navstrat_sim.contract import share_dir
from navstrat_sim.world.fastsim_xml import load_fastsim_xml
from navstrat_sim.world.model import World, WorldError
from navstrat_sim.world.yaml_format import load_pbm_world, parse_world, read_yaml

WORLDS_DIR = share_dir() / 'worlds'
DEFAULT_WORLD = WORLDS_DIR / 'entonnoir.yaml'
WORLD_SUFFIXES = ('.yaml', '.yml', '.xml', '.pbm')


def builtin_worlds() -> list[str]:
    """The names of the built-in worlds (the stems of :data:`WORLDS_DIR`'s world files), sorted."""
    return sorted({p.stem for p in WORLDS_DIR.iterdir() if p.suffix.lower() in WORLD_SUFFIXES})


def resolve_world_path(path: str | Path) -> Path:
    """A world path; a bare name such as ``entonnoir`` means the first of worlds/entonnoir.{yaml,yml,xml,pbm}."""
    path = Path(path)
    if not path.suffix and not path.exists():
        for suffix in WORLD_SUFFIXES:
            if (WORLDS_DIR / f'{path}{suffix}').exists():
                return WORLDS_DIR / f'{path}{suffix}'
    return path


def load_world(world: str | Path | World | None = None) -> World:
    """The world of ``world``: a file of any format, a built-in name, a :class:`World` (as is); None or '': the default."""
    if isinstance(world, World):
        return world
    if world is None or world == '':
        world = DEFAULT_WORLD
    if not isinstance(world, (str, Path)):
        msg = f'a world is a world file, a built-in world name or a navstrat_sim.world.World, got {world!r}'
        raise WorldError(msg)
    path = resolve_world_path(world)
    suffix = path.suffix.lower()
    if not path.is_file():
        if path.is_dir():
            reason = 'it is a directory'
        elif not path.suffix and len(path.parts) == 1:
            reason = f'no such file, and no built-in world of that name (built-in: {", ".join(builtin_worlds())})'
        else:
            reason = 'no such file'
        msg = f'cannot read world file {path}: {reason}'
        raise WorldError(msg)
    if suffix == '.xml':
        return load_fastsim_xml(path)
    if suffix == '.pbm':
        return load_pbm_world(path)
    if suffix not in ('.yaml', '.yml'):
        msg = f'world file {path}: unknown format {path.suffix or "(no suffix)"!r} (expected {", ".join(WORLD_SUFFIXES)})'
        raise WorldError(msg)
    return parse_world(read_yaml(path), str(path))
