"""Message types without ROS: rosbags' Jazzy typestore, extended with the project's and any installed
package's definitions. Deserialisation of recorded bytes (ptz_typestore().deserialize_cdr) and the
definitions a recording stores (TypeCatalog.definition) both come from here, as does the installed
Python class of a type the nodes subscribe or publish raw (load_msg_type).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.base import Nodetype
from rosbags.typesys.store import Typestore


def _installed_share(pkg: str) -> Path:
    # import cost: the ament index is only needed for a type the typestore lacks
    from ament_index_python.packages import get_package_share_directory

    return Path(get_package_share_directory(pkg))


def _msg_dir() -> Path:
    """The ptz_msgs/msg directory: the source tree next to this package, else the installed share."""
    here = Path(__file__).resolve()
    for parent in here.parents:
        for cand in (parent / "ptz_msgs" / "msg", parent / "src" / "ptz_msgs" / "msg"):
            if cand.is_dir():
                return cand
    return _installed_share("ptz_msgs") / "msg"


def ptz_typestore(msg_dir: Path | None = None) -> Typestore:
    """rosbags' Jazzy typestore with every ptz_msgs message type registered."""
    store = get_typestore(Stores.ROS2_JAZZY)
    types: dict[str, Any] = {}
    for f in sorted(Path(msg_dir or _msg_dir()).glob("*.msg")):
        types.update(get_types_from_msg(f.read_text(), f"ptz_msgs/msg/{f.stem}"))
    store.register(types)
    return store


def _names(node: Any, detail: Any) -> Iterable[str]:
    if node == Nodetype.NAME:
        yield detail
    elif node in (Nodetype.ARRAY, Nodetype.SEQUENCE):
        (sub_node, sub_detail), _ = detail
        yield from _names(sub_node, sub_detail)


class TypeCatalog:
    """Message definitions (ros2msg text) and RIHS01 hashes for any installed message type.

    Starts from rosbags' Jazzy typestore; a type it lacks (ptz_msgs, test_msgs, ...) is parsed from
    the package's installed `share/<pkg>/msg/<Type>.msg`, with its dependencies, on first use.
    """

    def __init__(self, share_dir_of: Callable[[str], str | Path] | None = None) -> None:
        self.store = get_typestore(Stores.ROS2_JAZZY)
        self._share_dir_of = share_dir_of

    def _share(self, pkg: str) -> Path:
        if self._share_dir_of is not None:
            return Path(self._share_dir_of(pkg))
        return _installed_share(pkg)

    def _ensure(self, msgtype: str, depth: int = 0) -> None:
        if msgtype in self.store.fielddefs:
            return
        if depth > 32:
            raise ValueError(f"type nesting too deep at {msgtype}")
        pkg, kind, name = msgtype.split("/")
        path = self._share(pkg) / kind / f"{name}.msg"
        if not path.exists():
            raise FileNotFoundError(f"no definition {path} for {msgtype}")
        types = get_types_from_msg(path.read_text(), msgtype)
        for _, fields in types.values():
            for _, (node, detail) in fields:
                for dep in _names(node, detail):
                    self._ensure(dep, depth + 1)
        self.store.register(types)

    def definition(self, msgtype: str) -> tuple[str, str]:
        """(ros2msg definition text incl. dependencies, RIHS01 hash) of `msgtype`."""
        self._ensure(msgtype)
        msgdef, _ = self.store.generate_msgdef(msgtype, ros_version=2)
        return msgdef, self.store.hash_rihs01(msgtype)


def load_msg_type(type_name: str) -> Any:
    """'pkg/msg/Type' (or 'pkg/srv/Type_Event', 'pkg/Type') -> the installed Python message class."""
    parts = type_name.split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3 or not all(parts):
        raise ImportError(f"malformed type name {type_name!r}")
    pkg, kind, name = parts
    module = importlib.import_module(f"{pkg}.{kind}")
    if hasattr(module, name):
        return getattr(module, name)
    base, _, suffix = name.rpartition("_")
    if base and hasattr(module, base) and hasattr(getattr(module, base), suffix):
        return getattr(getattr(module, base), suffix)  # e.g. test_msgs.srv.BasicTypes.Event
    raise ImportError(f"{pkg}.{kind} has no {name}")
