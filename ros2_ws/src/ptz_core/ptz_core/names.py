"""Topic names of a camera network: every node uses relative names, so `__ns` moves a whole network.

A network in namespace NS has its network topics (``tracks``, ``plan``, ``ground_truth``,
``gps/<unit>/fix``, ``diagnostics`` ...) in NS and each camera's topics in NS/<camera_id>. A camera
driver runs either in its camera's namespace (NS/<camera_id>, the orchestrator's way) or in the
network's namespace with a ``camera_id`` parameter; ``camera_namespace`` tells the two apart.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

_TOKEN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


@dataclass(frozen=True)
class CameraNames:
    """How a camera node names its topics."""

    camera_id: str  # "" when neither the parameter nor the namespace gives one
    camera_prefix: str  # prepended to the camera's topics ("" or "<camera_id>/", relative)
    network_prefix: str  # prepended to the network's topics ("" relative, or the absolute parent "/NS/")

    def camera(self, topic: str) -> str:
        """A per-camera topic (``ptz/state``, ``detections`` ...)."""
        return self.camera_prefix + topic

    def network(self, topic: str) -> str:
        """A network topic (``ground_truth``, ``plan``, ``diagnostics`` ...)."""
        return self.network_prefix + topic


def camera_namespace(namespace: str, camera_id_param: str = "") -> CameraNames:
    """Split a camera node's namespace into its camera id and the prefixes of its topic names.

    The camera id is the parameter, else the namespace's last component. When that last component is
    the camera id the node runs in the camera's namespace: its camera topics are relative ("ptz/state")
    and its network is the parent namespace ("/a/cam1" -> "/a/ground_truth"; "/cam1" ->
    "/ground_truth"). Otherwise the namespace is the network's: "<camera_id>/ptz/state" and
    "ground_truth", both relative.
    """
    parts = [p for p in namespace.split("/") if p]
    camera_id = camera_id_param or (parts[-1] if parts else "")
    if parts and parts[-1] == camera_id:
        parent = "/".join(parts[:-1])
        return CameraNames(camera_id, "", f"/{parent}/" if parent else "/")
    return CameraNames(camera_id, f"{camera_id or 'unknown_camera'}/", "")


def normalize_namespace(namespace: str) -> str:
    """"a", "/a/", "/a//b" -> "/a", "/a/b"; "" and "/" -> "/" (the root). ValueError naming the bad part
    when a component is not a ROS name token (letters, digits, underscores; no leading digit)."""
    parts = [p for p in namespace.split("/") if p]
    for part in parts:
        if not _TOKEN.fullmatch(part):
            raise ValueError(f"namespace {namespace!r}: {part!r} is not a ROS name token "
                             "(letters, digits and underscores, not starting with a digit)")
    return "/" + "/".join(parts)


def in_namespace(namespace: str, relative: str) -> str:
    """The absolute name of ``relative`` in ``namespace`` ("/a", "tracks" -> "/a/tracks")."""
    ns = normalize_namespace(namespace)
    return (ns.rstrip("/") + "/" + relative.lstrip("/")) if relative else ns


def move_namespace(name: str, old: str, new: str) -> str:
    """An absolute name inside ``old`` moved into ``new`` ("/a/cam1/detections", "/a", "/b" ->
    "/b/cam1/detections"); names outside ``old`` are returned unchanged."""
    rel = strip_namespace(name, old)
    return name if rel is None else in_namespace(new, rel)


def strip_namespace(name: str, namespace: str) -> str | None:
    """``name`` relative to ``namespace`` ("/a/cam1/detections", "/a" -> "cam1/detections"), or None
    when the name is not inside it. The root namespace ("" or "/") holds every absolute name."""
    ns = "/" + namespace.strip("/")
    prefix = ns if ns.endswith("/") else ns + "/"
    return name[len(prefix):] if name.startswith(prefix) else None
