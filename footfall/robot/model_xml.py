"""A model file read as XML, without a simulator: a URDF as it is, an MJCF with its `<include>`s
followed as MuJoCo follows them (each file named relative to the main file's folder, its root's
children put in the include's place)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

from footfall.errors import RobotError


def _parse(path: Path, included_by: Path | None) -> ET.Element:
    if not path.is_file():
        raise RobotError(f"{included_by}: <include file> {path} does not exist")
    try:
        return ET.parse(path).getroot()
    except ET.ParseError as err:
        raise RobotError(f"{path}: not an XML model file ({err})") from None


def _expand(element: ET.Element, folder: Path, source: Path, files: list[Path]) -> None:
    """Replace every <include> below `element` by the children of the file it names, in place."""
    children = []
    for child in element:
        if child.tag != "include":
            _expand(child, folder, source, files)
            children.append(child)
            continue
        path = (folder / child.get("file", "")).resolve()
        if path in files:
            raise RobotError(f"{source}: {path.name} is included twice or includes itself")
        files.append(path)
        root = _parse(path, source)
        _expand(root, folder, path, files)
        children.extend(root)
    element[:] = children


def read_model(path: Path) -> tuple[ET.Element, list[Path]]:
    """(the model's XML tree with includes in place, the files it was read from: the model first)."""
    path = path.resolve()
    root = _parse(path, None)
    files = [path]
    if root.tag == "mujoco":
        _expand(root, path.parent, path, files)
    return root, files


def model_names(root: ET.Element) -> tuple[set[str], set[str]]:
    """(bodies, joints) named in a URDF's tree (links) or an MJCF's (bodies)."""
    body_tag = "link" if root.tag == "robot" else "body"
    return ({e.get("name") for e in root.iter(body_tag)}, {e.get("name") for e in root.iter("joint")})
