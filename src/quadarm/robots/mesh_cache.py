"""Convert a description's mesh file once into binary STL files MuJoCo reads, and cache them.

A source file (Collada ``.dae`` through trimesh and pycollada, or STL / OBJ / PLY) is read as a
scene; every geometry instance is moved by its scene-graph transform (a mirroring transform
reverses the face winding, so the normals still point out), and the instances are merged into
one mesh *per diffuse colour*: a MuJoCo mesh has one material, so a two-colour leg becomes two
parts. A Collada ``<unit meter>`` other than 1 is applied; ``up_axis`` is ignored, as ROS tools
do (the example-robot-data files tagged ``Y_UP`` hold z-up data).

Simplification rule. MuJoCo's STL reader refuses files of more than 200 000 triangles, and
compiling costs ≈ 3 µs per triangle (measured: 0.77 s for B1's 250 639-triangle trunk) besides
the rendering cost on a software renderer. A source with more than ``max_faces`` triangles
(:data:`MAX_FACES`, 10 000) is reduced to ``max_faces`` in total by quadric decimation
(fast-simplification, through trimesh), each colour part in proportion to its size but never
below ``min(its size, MIN_PART_FACES)``. Parts with fewer than 4 vertices or no area are dropped
(MuJoCo needs 4 vertices and a non-zero surface).

Cache. Files go to ``$QUADARM_CACHE/meshes`` (default ``$XDG_CACHE_HOME/quadarm/meshes``, else
``~/.cache/quadarm/meshes``), named by a hash of the converter version, the source's resolved
path, modification time and size, and ``max_faces``. A JSON manifest ``<hash>.json`` lists the
parts and their colours; it is written last and atomically (like every file here: a temporary
file in the same folder, then :func:`os.replace`), so a manifest that exists is complete and
concurrent processes converting the same file are harmless.
"""

from __future__ import annotations

import hashlib
import io
import json
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from quadarm.disk_cache import cache_root, write_atomic
from quadarm.errors import ConfigError, DescriptionError

#: Bump when the conversion changes, so that old cache entries are not reused.
CONVERTER_VERSION = 1
#: Triangle budget of one source file (all its colour parts together).
MAX_FACES = 10_000
#: A colour part is never decimated below this many triangles (or its own size).
MIN_PART_FACES = 200
#: MuJoCo's binary-STL reader refuses more triangles than this.
STL_FACE_LIMIT = 200_000
#: Smallest part surface kept [m²].
MIN_AREA_M2 = 1e-10

Rgba = tuple[float, float, float, float]


@dataclass(frozen=True)
class MeshPart:
    """One converted part of a source mesh: its STL file, colour and size.

    Attributes:
        path: the cached binary STL file (metres, the source file's frame).
        rgba: the part's diffuse colour in [0, 1], or ``None`` when the source defines none.
        faces: number of triangles in the file.
    """

    path: Path
    rgba: Rgba | None
    faces: int


def cache_dir() -> Path:
    """Folder of converted meshes: ``meshes/`` in quadarm's cache folder
    (:func:`quadarm.disk_cache.cache_root`: ``$QUADARM_CACHE`` or the user's cache folder)."""
    return cache_root() / "meshes"


def cache_key(source: Path, max_faces: int = MAX_FACES) -> str:
    """Hash naming the cache entry of ``source`` (changes when the file or the rule changes)."""
    st = source.stat()
    text = f"{CONVERTER_VERSION}|{source.resolve()}|{st.st_mtime_ns}|{st.st_size}|{max_faces}"
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def converted_parts(
    source: Path, cache: Path | None = None, max_faces: int = MAX_FACES
) -> tuple[MeshPart, ...]:
    """The cached parts of ``source``, converting it first if no complete entry exists.

    Args:
        source: a mesh file trimesh reads (``.dae``, ``.stl``, ``.obj``, ``.ply``).
        cache: cache folder (default :func:`cache_dir`).
        max_faces: triangle budget of the source (see the module docstring).

    Raises:
        DescriptionError: the file is missing or cannot be read as a mesh.
        ConfigError: ``max_faces`` is outside [MIN_PART_FACES, STL_FACE_LIMIT].
    """
    if not (isinstance(max_faces, int) and MIN_PART_FACES <= max_faces <= STL_FACE_LIMIT):
        raise ConfigError(
            f"max_faces={max_faces!r} is out of range; valid: {MIN_PART_FACES} … {STL_FACE_LIMIT}"
        )
    source = Path(source)
    if not source.is_file():
        raise DescriptionError(f"mesh file {source} does not exist")
    folder = Path(cache) if cache is not None else cache_dir()
    key = cache_key(source, max_faces)
    parts = _read_manifest(folder, key)
    if parts is None:
        parts = _convert(source, folder, key, max_faces)
    return parts


# ------------------------------------------------------------------------------ the cache
def _read_manifest(folder: Path, key: str) -> tuple[MeshPart, ...] | None:
    try:
        entry = json.loads((folder / f"{key}.json").read_text())
        parts = tuple(
            MeshPart(
                folder / p["file"],
                None if p["rgba"] is None else _rgba(p["rgba"]),
                int(p["faces"]),
            )
            for p in entry["parts"]
        )
    except (OSError, ValueError, KeyError, TypeError):
        return None
    if not all(p.path.is_file() for p in parts):
        return None
    return parts


# ------------------------------------------------------------------------------ conversion
def _convert(source: Path, folder: Path, key: str, max_faces: int) -> tuple[MeshPart, ...]:
    import trimesh

    groups: dict[tuple[int, ...] | None, list[trimesh.Trimesh]] = {}
    for mesh, rgba in _instances(source):
        colour = None if rgba is None else tuple(round(255 * c) for c in rgba)
        groups.setdefault(colour, []).append(mesh)
    merged = [(colour, _clean(trimesh.util.concatenate(ms))) for colour, ms in groups.items()]
    merged = [(c, m) for c, m in merged if len(m.vertices) >= 4 and m.area > MIN_AREA_M2]
    total = sum(len(m.faces) for _, m in merged)
    if total == 0:
        raise DescriptionError(f"mesh file {source} holds no triangles")
    parts = []
    for i, (colour, mesh) in enumerate(merged):
        if total > max_faces:
            n = len(mesh.faces)
            target = max(min(n, MIN_PART_FACES), round(n * max_faces / total))
            if target < n:
                mesh = _clean(mesh.simplify_quadric_decimation(face_count=target))
        name = f"{key}-{i}.stl"
        write_atomic(folder / name, trimesh.exchange.stl.export_stl(mesh))
        rgba = None if colour is None else _rgba([c / 255 for c in colour])
        parts.append(MeshPart(folder / name, rgba, len(mesh.faces)))
    manifest = {
        "source": str(source.resolve()),
        "converter": CONVERTER_VERSION,
        "faces_in": total,
        "parts": [{"file": p.path.name, "rgba": p.rgba, "faces": p.faces} for p in parts],
    }
    write_atomic(folder / f"{key}.json", json.dumps(manifest, indent=1).encode())
    return tuple(parts)


def _instances(source: Path) -> Iterator[tuple[Any, Rgba | None]]:
    """Each geometry instance of the file, moved into the file's frame [m], with its colour."""
    import trimesh

    scene = _load_scene(source)
    unit = 1.0
    if scene.units not in (None, "meters", "m"):
        unit = float(trimesh.units.unit_conversion(scene.units, "meters"))
    for node in scene.graph.nodes_geometry:
        transform, name = scene.graph[node]
        geom = scene.geometry[name]
        if not isinstance(geom, trimesh.Trimesh) or len(geom.faces) == 0:
            continue
        mesh = trimesh.Trimesh(
            vertices=np.array(geom.vertices), faces=np.array(geom.faces), process=False
        )
        matrix = np.array(transform, dtype=float)
        matrix[:3] *= unit
        mesh.apply_transform(matrix)
        yield mesh, _colour(geom.visual)


def _load_scene(source: Path) -> Any:
    import trimesh

    try:
        scene = trimesh.load_scene(str(source))
        if source.suffix.lower() == ".dae" and not scene.geometry:
            # pycollada drops a whole node whose <instance_material> names a material it could
            # not load (ANYmal B's foot: a missing texture); without those bindings it loads
            scene = trimesh.load_scene(io.BytesIO(_without_broken_materials(source)), "dae")
    except Exception as exc:  # trimesh / pycollada raise many unrelated types
        raise DescriptionError(f"mesh file {source} cannot be read: {exc}") from exc
    return scene


def _without_broken_materials(source: Path) -> bytes:
    import collada

    ignore = [collada.common.DaeError]  # the base class: every pycollada error is tolerated
    loaded = {"#" + m.id for m in collada.Collada(str(source), ignore=ignore).materials}
    root = ET.parse(source).getroot()
    ns = root.tag[: root.tag.index("}") + 1] if root.tag.startswith("{") else ""
    if ns:
        ET.register_namespace("", ns[1:-1])  # write the default namespace back unprefixed
    for parent in root.iter(ns + "technique_common"):
        for inst in parent.findall(ns + "instance_material"):
            if inst.get("target") not in loaded:
                parent.remove(inst)
    return ET.tostring(root)


def _colour(visual: Any) -> Rgba | None:
    """Diffuse colour of a trimesh visual in [0, 1], or ``None`` when the file gives none."""
    kind = getattr(visual, "kind", None)
    if kind == "texture":
        material = getattr(visual, "material", None)
        if material is None:
            return None
        return _rgba(np.asarray(material.main_color, dtype=float) / 255.0)
    if kind in ("face", "vertex"):
        return _rgba(np.asarray(visual.main_color, dtype=float) / 255.0)
    return None


def _clean(mesh: Any) -> Any:
    mesh.merge_vertices()
    mesh.update_faces(mesh.nondegenerate_faces())
    mesh.remove_unreferenced_vertices()
    return mesh


def _rgba(values: Any) -> Rgba:
    v = [float(x) for x in values]
    if len(v) == 3:
        v.append(1.0)
    r, g, b, a = (min(max(x, 0.0), 1.0) for x in v[:4])
    return (r, g, b, a)
