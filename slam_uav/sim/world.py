"""Load a world's committed URDF into a pybullet client.

The URDF is generated offline (``python tools/build_worlds.py``) and read here as is; the
world body is fixed-base and static. Its base link (index -1) is the floor, so a contact or
ray hit on the world body can be classified by its link index. A large world's walls are a few
concave mesh links named ``walls_<ix>_<iy>`` (see :mod:`slam_uav.world.world_urdf`); its link
count is checked before pybullet parses the file (:func:`check_world_links`), since pybullet
crashes without a word on bodies of many thousand links.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import pybullet as p

from slam_uav.errors import UserError
from slam_uav.world.world_spec import WorldSpec
from slam_uav.world.world_urdf import check_world_links, world_link_names

FLOOR_LINK_INDEX = -1


@dataclass(frozen=True)
class LoadedWorld:
    """A world body in one pybullet client.

    ``link_index_by_name`` maps every link name (a solid's, ``wall_3_1``, ``cube_2``, ..., or a
    large world's wall mesh, ``walls_2_3``), ``floor`` (-1, the base) and ``ceiling`` to its
    pybullet link index.
    """

    body_id: int
    link_index_by_name: dict[str, int]
    floor_link_index: int
    ceiling_link_index: int
    urdf_path: Path
    link_name_by_index: dict[int, str] = field(repr=False, default_factory=dict)

    @property
    def floor_link_names(self) -> tuple[str, ...]:
        """Names of the links the vehicle may stand on (contacts there before take-off are fine)."""
        return (self.link_name_by_index[self.floor_link_index],)

    def is_floor(self, link_index: int) -> bool:
        return link_index == self.floor_link_index

    def is_ceiling(self, link_index: int) -> bool:
        return link_index == self.ceiling_link_index

    def is_map_solid(self, link_index: int) -> bool:
        """True for walls and obstacles (what the 2D map should contain)."""
        return link_index in self.link_name_by_index and not (
            self.is_floor(link_index) or self.is_ceiling(link_index)
        )


def load_world(client_id: int, spec: WorldSpec, urdf_file: Path | None = None) -> LoadedWorld:
    """Load ``spec``'s committed URDF (default :attr:`WorldSpec.urdf_file`) into ``client_id``.

    Raises :class:`UserError` when the URDF is missing, does not match the spec's solids or
    would have more links than pybullet loads safely (checked before loading).
    """
    path = Path(urdf_file) if urdf_file is not None else spec.urdf_file
    stale = f"run python tools/build_worlds.py to (re)generate {path}"
    if not path.is_file():
        raise UserError(f"world '{spec.name}' has no URDF at {path}; {stale}")
    link_names = world_link_names(spec)
    try:  # the file's own count too: a stale or foreign URDF must not crash pybullet either
        in_file = path.read_text().count("<link ") - 1
    except (OSError, UnicodeDecodeError) as exc:
        raise UserError(f"cannot read world URDF {path}: {exc}") from None
    check_world_links(spec, max(len(link_names), in_file))
    try:
        body = p.loadURDF(str(path), useFixedBase=True, physicsClientId=client_id)
    except p.error as exc:
        raise UserError(f"cannot load world URDF {path}: {exc}") from None
    names = {p.getBodyInfo(body, physicsClientId=client_id)[0].decode(): FLOOR_LINK_INDEX}
    for j in range(p.getNumJoints(body, physicsClientId=client_id)):
        names[p.getJointInfo(body, j, physicsClientId=client_id)[12].decode()] = j
    expected = {*link_names, "floor"}
    if set(names) != expected:
        p.removeBody(body, physicsClientId=client_id)
        raise UserError(f"world URDF {path} does not match spec '{spec.name}'; {stale}")
    return LoadedWorld(
        body_id=body,
        link_index_by_name=names,
        floor_link_index=FLOOR_LINK_INDEX,
        ceiling_link_index=names["ceiling"],
        urdf_path=path,
        link_name_by_index={i: n for n, i in names.items()},
    )
