"""``--world``: one place that turns a world name or file into a loadable :class:`WorldSpec`.

Accepted (:func:`world_kind` decides, from the text alone and the file's content):

* a shipped world's name (``map2``; ``slam-uav worlds`` lists them);
* a world spec YAML (``.yaml``/``.yml`` without an ``image`` key);
* a ROS map_server map: its YAML (``.yaml``/``.yml`` with ``image:``), see
  :mod:`slam_uav.world.map_world`;
* a HouseExpo plan (``.json``), see :mod:`slam_uav.world.houseexpo`.

Every spec returned has a URDF pybullet can load: shipped worlds (and spec files with a URDF
beside them) keep their committed one; for the others the URDF is generated from the spec
into :func:`urdf_cache_dir`, under a name holding the SHA-256 of its text, written atomically
(temporary name, then rename), so concurrent workers of a sweep can all load the world from its
path string. A large world's wall meshes (OBJ files, see :mod:`slam_uav.world.world_urdf`) are
written beside its URDF first, each under a name holding its own SHA-256, so a URDF on disk
always finds its meshes. Imports are remembered per process (keyed by the file's path, size and
modification time), since a sweep resolves the same world once per run.
"""

from __future__ import annotations

import functools
import hashlib
import os
import re
from pathlib import Path

import yaml

from slam_uav.errors import UserError
from slam_uav.io.atomic import atomic_write_text
from slam_uav.world.world_spec import (
    WorldSpec,
    list_world_names,
    load_world_spec,
    worlds_dir,
)
from slam_uav.world.world_urdf import world_urdf_files

WORLD_FILE_SUFFIXES = (".yaml", ".yml", ".json")
_NAME = re.compile(r"^[a-z][a-z0-9_]*$")


def looks_like_path(text: str | Path) -> bool:
    """True when ``text`` names a file rather than a shipped world."""
    if isinstance(text, Path):
        return True
    return "/" in text or os.sep in text or Path(text).suffix.lower() != ""


def world_kind(name_or_path: str | Path) -> str:
    """``"name"``, ``"spec"``, ``"map_server"`` or ``"houseexpo"``; :class:`UserError` for a
    missing file or one of another type."""
    if not looks_like_path(name_or_path):
        return "name"
    path = Path(name_or_path)
    if not path.exists():
        raise UserError(f"world file {path} does not exist")
    if not path.is_file():
        raise UserError(f"world file {path} is not a file")
    suffix = path.suffix.lower()
    if suffix == ".json":
        return "houseexpo"
    if suffix in (".pgm", ".png"):
        raise UserError(f"{path} is a map image: pass its map_server YAML (with image: ...)")
    if suffix not in (".yaml", ".yml"):
        raise UserError(
            f"world file {path}: unknown type '{suffix}' (a world spec or map_server .yaml, "
            "or a HouseExpo .json)"
        )
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, UnicodeDecodeError, yaml.YAMLError, RecursionError):
        return "spec"  # the spec loader reports the problem in its own words
    return "map_server" if isinstance(data, dict) and "image" in data else "spec"


def resolve_world(name_or_path: str | Path) -> WorldSpec:
    """The world named or stored at ``name_or_path``, ready to load (see module docstring)."""
    kind = world_kind(name_or_path)
    if kind == "name":
        known = list_world_names()
        if name_or_path not in known:
            raise UserError(f"unknown world '{name_or_path}' (known: {', '.join(known)})")
        return load_world_spec(str(name_or_path))
    path = Path(name_or_path).resolve()
    stat = path.stat()
    spec = _load_cached(kind, str(path), stat.st_size, stat.st_mtime_ns)
    return spec.model_copy(deep=True)


@functools.lru_cache(maxsize=64)
def _load_cached(kind: str, path: str, size: int, mtime_ns: int) -> WorldSpec:
    del size, mtime_ns  # part of the cache key only
    if kind == "houseexpo":
        from slam_uav.world.houseexpo import import_houseexpo

        spec = import_houseexpo(path)
    elif kind == "map_server":
        from slam_uav.world.map_world import import_map_server

        spec = import_map_server(path)
    else:
        spec = load_world_spec(Path(path))
    ensure_urdf(spec)
    return spec


def urdf_cache_dir() -> Path:
    """Where generated world URDFs go: ``$SLAM_UAV_CACHE_DIR/worlds``, else
    ``$XDG_CACHE_HOME/slam_uav/worlds``, else ``~/.cache/slam_uav/worlds``."""
    root = os.environ.get("SLAM_UAV_CACHE_DIR")
    if root:
        return Path(root) / "worlds"
    xdg = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(xdg) / "slam_uav" / "worlds"


def ensure_urdf(spec: WorldSpec) -> Path:
    """The URDF ``spec`` loads from; generated into :func:`urdf_cache_dir` (and set on the
    spec, with its mesh files if any) when the spec has no committed one."""
    if spec.urdf_file.is_file():
        return spec.urdf_file
    return _write_cached_urdf(spec, *world_urdf_files(spec))


def own_urdf(spec: WorldSpec) -> Path:
    """Like :func:`ensure_urdf`, for a spec built or changed in code: the URDF it loads from
    holds exactly its geometry. A committed URDF it points at is kept only when its text is
    the spec's (a copy of ``map2`` with one more wall must not fly in ``map2.urdf``); else the
    URDF is generated into :func:`urdf_cache_dir` (and set on the spec)."""
    text, meshes = world_urdf_files(spec)
    current = spec.urdf_file
    try:
        if current.is_file() and current.read_text() == text:
            return current
    except OSError:
        pass
    return _write_cached_urdf(spec, text, meshes)


def _write_cached_urdf(spec: WorldSpec, text: str, meshes: dict[str, str]) -> Path:
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    folder = urdf_cache_dir()
    path = folder / f"{spec.name}-{digest}.urdf"
    if not path.is_file():
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise UserError(f"cannot create the URDF cache {folder}: {exc.strerror}") from None
        for name, obj in meshes.items():  # before the URDF that names them
            if not (folder / name).is_file():
                atomic_write_text(folder / name, obj)
        atomic_write_text(path, text)
    spec.use_urdf(path)
    return path


def world_label(name_or_path: str) -> str:
    """A short, file-name-safe label of a world argument (its name, or the file's stem)."""
    text = Path(name_or_path).stem if looks_like_path(name_or_path) else name_or_path
    return re.sub(r"[^A-Za-z0-9_.-]", "_", text) or "world"


def is_shipped(spec: WorldSpec) -> bool:
    """True for a world of :func:`slam_uav.world.world_spec.worlds_dir`."""
    src = spec.source_path
    return src is not None and src.parent == worlds_dir().resolve()


def spec_yaml_text(spec: WorldSpec) -> str:
    """``spec`` as world spec YAML (every field; floats as Python writes them, so the file
    loads back to the same spec)."""
    data = spec.model_dump(mode="json")
    # every line of the description a comment of printable characters (YAML refuses control
    # characters even in comments): an imported plan's id may hold anything
    lines = (
        "".join(c if c.isprintable() else " " for c in t) for t in spec.description.splitlines()
    )
    header = "".join(f"# {line}\n" for line in lines)
    return header + yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=100)


def write_spec(spec: WorldSpec, path: str | Path) -> WorldSpec:
    """Write ``spec`` to ``path`` (a ``.yaml`` whose stem names the world) atomically, after
    proving that the text loads back to the same spec; returns the spec as named there."""
    path = check_spec_path(path)
    named = spec.model_copy(update={"name": path.stem})
    text = spec_yaml_text(named)
    back = WorldSpec.model_validate(yaml.safe_load(text))
    if back.model_dump(mode="json") != named.model_dump(mode="json"):
        raise RuntimeError("the spec YAML does not load back to the same spec")
    atomic_write_text(path, text)
    return back


def check_spec_path(path: str | Path) -> Path:
    """``path`` if a world spec can be written there (``.yaml``, its stem a world name, its
    folder existing); :class:`UserError` otherwise."""
    path = Path(path)
    if path.suffix.lower() not in (".yaml", ".yml"):
        raise UserError(f"spec file {path} must end in .yaml")
    if not _NAME.match(path.stem):
        raise UserError(
            f"spec file name '{path.stem}' is not a world name (lower-case letters, digits "
            "and _, starting with a letter): the name in the file must match it"
        )
    if not path.parent.is_dir():
        raise UserError(f"cannot write {path}: folder {path.parent} does not exist")
    return path


# --------------------------------------------------------------------------- world lists

GENERATED_AREA_M2 = 120.0
"""Footprint of the worlds of ``generated:N[:seed]``, m²."""
GENERATED_OBSTACLES = 4
_GENERATED = re.compile(r"^generated:(\d+)(?::(\d+))?$")


def parse_world_list(text: str) -> list[str | tuple[int, int]]:
    """Entries of a comma-separated ``--worlds``: a world argument (name or path, checked with
    :func:`resolve_world`) or ``(count, first_seed)`` for ``generated:N[:seed]`` (seed 0 by
    default). :class:`UserError` for a malformed entry or an unknown world."""
    entries: list[str | tuple[int, int]] = []
    for part in (p.strip() for p in text.split(",")):
        if not part:
            continue
        if part.startswith("generated"):
            m = _GENERATED.match(part)
            if not m or int(m.group(1)) < 1:
                raise UserError(f"--worlds: '{part}' is not generated:N or generated:N:SEED")
            entries.append((int(m.group(1)), int(m.group(2) or 0)))
        else:
            resolve_world(part)
            entries.append(part)
    return entries


def generated_world_path(folder: Path, seed: int) -> Path:
    """Where ``generated:`` puts the world of ``seed``: ``folder/worlds/gen_s<seed>.yaml``."""
    return Path(folder) / "worlds" / f"gen_s{seed}.yaml"


def materialize_world_list(entries: list[str | tuple[int, int]], folder: Path) -> list[str]:
    """World arguments for :func:`parse_world_list` entries: each ``generated`` entry becomes
    the spec files of its seeds, generated (:data:`GENERATED_AREA_M2`,
    :data:`GENERATED_OBSTACLES`) and written into ``folder/worlds`` so that worker processes
    load them by path; a file already holding the same spec is left as is. Order kept,
    duplicates dropped."""
    from slam_uav.world.floorplan import generate_floor_plan

    out: list[str] = []
    for entry in entries:
        if isinstance(entry, str):
            names = [entry]
        else:
            count, first = entry
            names = []
            for seed in range(first, first + count):
                path = generated_world_path(folder, seed)
                spec = generate_floor_plan(
                    seed, GENERATED_AREA_M2, GENERATED_OBSTACLES, name=path.stem
                )
                path.parent.mkdir(parents=True, exist_ok=True)
                text = spec_yaml_text(spec)
                if not (path.is_file() and path.read_text() == text):
                    write_spec(spec, path)
                names.append(str(path))
        out += [n for n in names if n not in out]
    return out
