"""ROS-free ``devices:`` block of a network file (a scenario YAML of a real site): which device each
camera is, for `ptz live` (scripts/orchestrator/devices.py starts a driver and a detection adapter
per device).

    devices:
      cam1: {protocol: onvif, address: 192.168.1.20:80, calibration: cam1_calibration.yaml,
             credentials_file: ~/.config/ptz/credentials.yaml, detector_topic: /yolo/cam1/detections}

Keys: ``protocol`` (onvif), ``address`` (host:port), optional ``profile_token``, ``calibration`` and
``credentials_file`` (paths relative to the network file), ``detector_topic`` (the detector's
vision_msgs/Detection2DArray; default the camera's ``detections_2d``).  Credentials themselves are
refused here: they come from the environment or the credentials file (ptz_drivers.credentials).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import yaml

PROTOCOLS = ("onvif",)
DEVICE_KEYS = {"protocol", "address", "profile_token", "calibration", "credentials_file", "detector_topic"}
SECRET_KEYS = {"user", "username", "password", "passwd", "secret", "token"}


class NetworkError(ValueError):
    """A devices block that cannot be used (names the camera and key)."""


@dataclass(frozen=True)
class DeviceSpec:
    camera_id: str
    protocol: str
    address: str
    profile_token: str = ""
    calibration: str = ""
    credentials_file: str = ""
    detector_topic: str = "detections_2d"


def _path(value: object, base: Path, where: str) -> str:
    if not isinstance(value, str) or not value:
        raise NetworkError(f"{where}: expected a path")
    p = Path(value).expanduser()
    return str(p if p.is_absolute() else (base / p).resolve())


def parse_devices(doc: object, camera_ids: list[str], base_dir: Path,
                  source: str = "network") -> list[DeviceSpec]:
    """The devices of a parsed network document, in the scenario's camera order; NetworkError."""
    raw = doc.get("devices", {}) if isinstance(doc, dict) else {}
    if raw is None:
        return []
    if not isinstance(raw, dict):
        raise NetworkError(f"{source}: devices must map camera ids to devices")
    out = []
    for cam, d in raw.items():
        where = f"{source}: devices.{cam}"
        if cam not in camera_ids:
            raise NetworkError(f"{where}: no such camera (cameras: {camera_ids})")
        if not isinstance(d, dict):
            raise NetworkError(f"{where}: expected a mapping of {sorted(DEVICE_KEYS)}")
        secrets = sorted(set(d) & SECRET_KEYS)
        if secrets:
            raise NetworkError(f"{where}: {secrets[0]} does not belong in the network file; give credentials "
                               "in the environment or a credentials_file (chmod 600)")
        unknown = sorted(set(d) - DEVICE_KEYS)
        if unknown:
            raise NetworkError(f"{where}: unknown key {unknown[0]} (allowed: {sorted(DEVICE_KEYS)})")
        protocol = d.get("protocol", "onvif")
        if protocol not in PROTOCOLS:
            raise NetworkError(f"{where}.protocol: {protocol!r} is not one of {list(PROTOCOLS)}")
        address = d.get("address")
        if not isinstance(address, str) or not address:
            raise NetworkError(f"{where}.address: expected host:port")
        paths = {k: _path(d[k], base_dir, f"{where}.{k}") if k in d else ""
                 for k in ("calibration", "credentials_file")}
        out.append(DeviceSpec(cam, protocol, address, str(d.get("profile_token", "")), paths["calibration"],
                              paths["credentials_file"], str(d.get("detector_topic", "detections_2d"))))
    order = {c: i for i, c in enumerate(camera_ids)}
    return sorted(out, key=lambda s: order[s.camera_id])


def load_devices(path: str | Path, camera_ids: list[str]) -> list[DeviceSpec]:
    """The devices of a network file (none for a built-in scenario name or a file without the block)."""
    p = Path(path)
    if not p.is_file():
        return []
    try:
        doc = yaml.safe_load(p.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as exc:
        raise NetworkError(f"{p}: {exc}") from exc
    return parse_devices(doc, camera_ids, p.resolve().parent, str(p))
