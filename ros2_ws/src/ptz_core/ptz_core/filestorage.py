"""Read OpenCV FileStorage files (XML, or YAML with its ``%YAML`` header) without OpenCV.

Calibrations of real networks come as cv2.FileStorage files; OpenCV's own parser raises bare
``cv2.error`` / ``SystemError`` on a malformed file and, after a run of malformed files, was seen to
corrupt its heap and abort the process (opencv-python 5.1.0), which a loader inside a node must never do.
This reader parses the two formats with the standard library and PyYAML and returns plain data:
opencv-matrix nodes as float arrays (rows x cols), sequences as lists, maps as dicts, numbers as
floats, strings as str. Every problem is a StorageError naming the file (and the key when known).
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np
import yaml

_MATRIX_TYPES = ("opencv-matrix", "opencv-nd-matrix")
_NUMBER = re.compile(r"^[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?$|^[-+]?\.?(?:inf|nan)$", re.IGNORECASE)


class StorageError(ValueError):
    """A FileStorage file cannot be read (message: "<file>: [<key>: ]<problem>")."""


def is_storage_file(path: Path, head: str) -> bool:
    """True for an OpenCV FileStorage file: XML, or YAML starting with the %YAML directive."""
    head = head.lstrip()
    return path.suffix.lower() == ".xml" or head.startswith("<?xml") or head.startswith("%YAML")


def read_storage(path: str | Path) -> dict[str, Any]:
    """The top-level keys of a FileStorage file as plain data (module doc)."""
    path = Path(path)
    try:
        text = path.read_text(errors="replace")
    except OSError as exc:
        raise StorageError(f"{path}: cannot read ({exc.strerror or exc})") from None
    if text.lstrip().startswith("<") or path.suffix.lower() == ".xml":
        return _read_xml(path, text)
    return read_opencv_yaml(path, text)


# ---------------------------------------------------------------- YAML


class _Loader(yaml.SafeLoader):
    """SafeLoader that also knows OpenCV's matrix tags."""


def _matrix_node(loader: yaml.SafeLoader, node: yaml.Node) -> Any:
    if not isinstance(node, yaml.MappingNode):
        mark = node.start_mark
        raise yaml.constructor.ConstructorError(None, None, "an opencv-matrix must be a mapping", mark)
    return {"__opencv_matrix__": loader.construct_mapping(node, deep=True)}


for _tag in _MATRIX_TYPES:
    _Loader.add_constructor(f"tag:yaml.org,2002:{_tag}", _matrix_node)


def read_opencv_yaml(path: Path, text: str) -> dict[str, Any]:
    """A FileStorage YAML (its %YAML:1.0 / %YAML 1.2 directive dropped; PyYAML reads no other)."""
    lines = text.splitlines()
    if lines and lines[0].lstrip().startswith("%YAML"):
        lines = lines[1:]
    try:
        doc = yaml.load("\n".join(lines), Loader=_Loader)
    except yaml.YAMLError as exc:
        raise StorageError(f"{path}: cannot read as YAML ({' '.join(str(exc).split())})") from None
    if doc is None:
        return {}
    if not isinstance(doc, dict):
        raise StorageError(f"{path}: top level must be a mapping")
    return {str(k): _resolve(v, path, str(k)) for k, v in doc.items()}


def _resolve(value: Any, path: Path, key: str) -> Any:
    """Plain data with matrices as arrays."""
    if isinstance(value, dict):
        if set(value) == {"__opencv_matrix__"}:
            return _matrix(value["__opencv_matrix__"], path, key)
        return {str(k): _resolve(v, path, f"{key}.{k}") for k, v in value.items()}
    if isinstance(value, list):
        return [_resolve(v, path, key) for v in value]
    if isinstance(value, bool):
        return value
    if isinstance(value, int):
        return float(value)
    return value


def _matrix(m: Any, path: Path, key: str) -> np.ndarray:
    """An opencv-matrix mapping {rows, cols, dt, data} as a (rows, cols) float array."""
    if not isinstance(m, dict) or "data" not in m:
        raise StorageError(f"{path}: {key}: an opencv-matrix needs rows, cols and data")
    data = m["data"]
    values = data if isinstance(data, list) else str(data).split()
    try:
        arr = np.asarray(values, dtype=float).reshape(-1)
        rows, cols = int(float(m.get("rows", arr.size))), int(float(m.get("cols", 1)))
    except (TypeError, ValueError) as exc:
        raise StorageError(f"{path}: {key}: matrix data not numeric ({exc})") from None
    if rows * cols != arr.size:
        raise StorageError(f"{path}: {key}: matrix of {rows}x{cols} has {arr.size} values")
    return arr.reshape(rows, cols)


# ---------------------------------------------------------------- XML


def _read_xml(path: Path, text: str) -> dict[str, Any]:
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise StorageError(f"{path}: not an OpenCV FileStorage file (XML: {exc})") from None
    if root.tag != "opencv_storage":
        raise StorageError(f"{path}: not an OpenCV FileStorage file (root <{root.tag}>)")
    return {child.tag: _xml_value(child, path, child.tag) for child in root}


def _xml_value(el: ET.Element, path: Path, key: str) -> Any:
    """An element as plain data: a matrix, a map (named children), a sequence (``_`` children or
    whitespace-separated numbers), a number or a string."""
    if el.get("type_id") in _MATRIX_TYPES:
        parts = {c.tag: (c.text or "") for c in el}
        return _matrix({k: v.strip() for k, v in parts.items()}, path, key)
    children = list(el)
    if children:
        if all(c.tag == "_" for c in children):
            return [_xml_value(c, path, key) for c in children]
        return {c.tag: _xml_value(c, path, f"{key}.{c.tag}") for c in children}
    text = (el.text or "").strip()
    if len(text) >= 2 and text[0] == text[-1] == '"':
        return text[1:-1]
    tokens = text.split()
    if tokens and all(_NUMBER.match(t) for t in tokens):
        numbers = [float(t) for t in tokens]
        return numbers[0] if len(numbers) == 1 else numbers
    return text if len(tokens) <= 1 else tokens

