"""Where a bag's storage files are and what its metadata.yaml declares (metadata versions 1-9).

Versions as rosbag2 writes them: 4 QoS as a YAML string, 5 per-file info, 6 custom_data, 7 type
hashes, 8 ros_distro, 9 QoS as a YAML list. A folder without metadata.yaml plays the folder's storage
files (with a warning); a single .mcap/.db3 file is a bag of its own.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from pathlib import Path, PurePath
from typing import Any

import yaml

from .errors import BagError
from .plugins import STORAGE_PLUGINS, STORAGE_SUFFIXES

_COMPRESSED_SUFFIXES = (".db3.zstd", ".mcap.zstd")
RECORDER_STATE = "recorder.yaml"  # written by ptz_bag's recorder beside metadata.yaml (recording.py)


@dataclass
class BagLayout:
    """A bag's storage files and the settings metadata.yaml gives for reading them."""

    path: Path
    meta: dict[str, Any] | None = None  # rosbag2_bagfile_information, None without metadata.yaml
    storage_files: list[Path] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    version: int | None = None
    storage_id: str | None = None  # None: each file's plugin from its suffix
    compression_mode: str = ""  # "", "file" or "message" (zstd)


@dataclass
class DeclaredInfo:
    """What metadata.yaml declares beside the topics."""

    custom_data: dict[str, str] = field(default_factory=dict)
    start_ns: int | None = None
    duration_ns: int | None = None
    ros_distro: str = ""
    message_count: int | None = None


def _natural_key(p: Path) -> list[Any]:
    return [int(s) if s.isdigit() else s for s in re.split(r"(\d+)", p.name)]


def _load_metadata(path: Path) -> dict[str, Any]:
    try:
        doc = yaml.safe_load(path.read_text())
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise BagError(f"{path}: cannot read metadata.yaml: {exc}") from None
    if not isinstance(doc, dict) or not isinstance(doc.get("rosbag2_bagfile_information"), dict):
        raise BagError(f"{path}: metadata.yaml has no 'rosbag2_bagfile_information' mapping")
    return doc["rosbag2_bagfile_information"]


def _files_from_metadata(layout: BagLayout) -> None:
    path = layout.path
    layout.meta = _load_metadata(path / "metadata.yaml")
    rel = layout.meta.get("relative_file_paths") or []
    if not isinstance(rel, list):
        raise BagError(f"{path}: metadata.yaml relative_file_paths is not a list")
    for r in rel:
        p = path / PurePath(str(r)).name
        if p.exists():
            layout.storage_files.append(p)
        else:
            layout.problems.append(f"storage file {p.name} listed in metadata.yaml is missing")
    if (path / RECORDER_STATE).exists():
        # ptz_bag's recorder creates a split's file, then lists it: a kill in between leaves it unlisted
        listed = set(layout.storage_files)
        for p in sorted((p for p in path.iterdir() if p.suffix == ".mcap" and p not in listed),
                        key=_natural_key):
            layout.storage_files.append(p)
            layout.warnings.append(f"storage file {p.name} is not listed in metadata.yaml; reading it too")
    if not rel:
        # Some v4 bags list no files; fall back to the folder's storage files.
        layout.storage_files = sorted((p for p in path.iterdir() if p.suffix in STORAGE_SUFFIXES),
                                      key=_natural_key)


def _files_from_folder(layout: BagLayout) -> None:
    path = layout.path
    layout.storage_files = sorted(
        (p for p in path.iterdir() if p.suffix in STORAGE_SUFFIXES or p.name.endswith(_COMPRESSED_SUFFIXES)),
        key=_natural_key)
    if not layout.storage_files:
        raise BagError(f"{path}: neither metadata.yaml nor .db3/.mcap storage files found")
    layout.warnings.append("no metadata.yaml: playing the storage files found in the folder "
                           f"({', '.join(p.name for p in layout.storage_files)})")


def _read_settings(layout: BagLayout) -> None:
    """Version, storage identifier and compression from metadata.yaml."""
    meta = layout.meta or {}
    version = meta.get("version")
    layout.version = version
    if not isinstance(version, int) or not 1 <= version <= 9:
        layout.warnings.append(f"metadata version {version!r} is outside 1-9; reading it anyway")
    storage_id = meta.get("storage_identifier")
    if storage_id in STORAGE_PLUGINS:
        layout.storage_id = storage_id
    else:
        layout.problems.append(f"storage_identifier {storage_id!r} is not supported "
                               f"({', '.join(STORAGE_PLUGINS)}); guessing from file suffixes")
    layout.compression_mode = str(meta.get("compression_mode") or "").lower()
    fmt = str(meta.get("compression_format") or "")
    if layout.compression_mode in ("file", "message") and fmt != "zstd":
        raise BagError(f"{layout.path}: compression format {fmt!r} is not supported (zstd only)")


def find_layout(path: Path) -> BagLayout:
    """Storage files and reading settings of the bag at `path`; BagError when there is nothing to read."""
    if not path.exists():
        raise BagError(f"bag {path} does not exist")
    layout = BagLayout(path)
    if path.is_dir():
        if (path / "metadata.yaml").exists():
            _files_from_metadata(layout)
        else:
            _files_from_folder(layout)
    elif path.suffix in STORAGE_SUFFIXES:
        layout.storage_files = [path]
    else:
        raise BagError(f"{path}: not a rosbag2 folder nor a .mcap/.db3 file")
    if layout.meta is not None:
        _read_settings(layout)
    if not layout.storage_files:
        raise BagError(f"{path}: no storage file to read ({'; '.join(layout.problems)})")
    return layout


def declared_info(meta: dict[str, Any] | None, warnings: list[str]) -> DeclaredInfo:
    """custom_data, starting time, duration, ros_distro and total message count of metadata.yaml."""
    info = DeclaredInfo()
    if meta is None:
        return info
    cd = meta.get("custom_data")
    if isinstance(cd, dict):
        info.custom_data = {str(a): str(b) for a, b in cd.items()}
    try:
        info.start_ns = int(meta["starting_time"]["nanoseconds_since_epoch"])
        info.duration_ns = int(meta["duration"]["nanoseconds"])
    except (KeyError, TypeError, ValueError):
        warnings.append("metadata.yaml has no valid starting_time/duration")
    info.ros_distro = str(meta.get("ros_distro") or "")
    total = meta.get("message_count")
    info.message_count = total if isinstance(total, int) else None
    return info


def declared_custom_data(path: str | Path) -> dict[str, str]:
    """A bag's custom_data from its metadata.yaml alone (no storage file is read); {} without one."""
    return declared_info(find_layout(Path(path)).meta, []).custom_data


# --- writing (the recorder and reindex) -------------------------------------------------------
def fsync_dir(path: Path) -> None:
    """Make a rename or a new file in folder `path` durable (power loss)."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def write_yaml_atomic(path: Path, doc: dict[str, Any]) -> None:
    """Write `doc` to `path` through a temporary file, fsync'd and renamed over it: after a crash
    the file is the old or the new one, never a part."""
    tmp = path.with_name(path.name + ".tmp")
    with tmp.open("w") as fh:
        fh.write(yaml.safe_dump(doc, sort_keys=False))
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    fsync_dir(path.parent)


@dataclass(frozen=True)
class FileEntry:
    """One storage file as metadata.yaml (version 9) lists it."""

    path: str
    start_ns: int
    duration_ns: int
    message_count: int


def bag_information(files: list[FileEntry], topics: list[dict[str, Any]],
                    custom_data: dict[str, str]) -> dict[str, Any]:
    """The metadata.yaml document (version 9, MCAP, as rosbag2 Jazzy writes it) of a bag.

    topics: {"topic_metadata": {...}, "message_count": n} entries, in order.
    """
    counted = [f for f in files if f.message_count]
    start = min((f.start_ns for f in counted), default=0)
    end = max((f.start_ns + f.duration_ns for f in counted), default=0)
    return {"rosbag2_bagfile_information": {
        "version": 9,
        "storage_identifier": "mcap",
        "relative_file_paths": [f.path for f in files],
        "duration": {"nanoseconds": max(0, end - start)},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": sum(f.message_count for f in files),
        "topics_with_message_count": topics,
        "compression_format": "",
        "compression_mode": "",
        "files": [{"path": f.path, "starting_time": {"nanoseconds_since_epoch": f.start_ns},
                   "duration": {"nanoseconds": f.duration_ns}, "message_count": f.message_count}
                  for f in files],
        "custom_data": dict(custom_data) or None,
        "ros_distro": "jazzy",
    }}


def file_entries(meta: dict[str, Any] | None) -> list[FileEntry]:
    """The `files` entries of metadata.yaml (version >= 5); [] when it has none."""
    out = []
    for f in (meta or {}).get("files") or []:
        try:
            out.append(FileEntry(PurePath(str(f["path"])).name,
                                 int(f["starting_time"]["nanoseconds_since_epoch"]),
                                 int(f["duration"]["nanoseconds"]), int(f["message_count"])))
        except (KeyError, TypeError, ValueError):
            continue
    return out


def read_recorder_state(path: Path) -> dict[str, Any] | None:
    """recorder.yaml of a bag folder (None when the bag was not written by ptz_bag's recorder)."""
    f = Path(path) / RECORDER_STATE
    try:
        doc = yaml.safe_load(f.read_text())
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        return None
    return doc if isinstance(doc, dict) else None
