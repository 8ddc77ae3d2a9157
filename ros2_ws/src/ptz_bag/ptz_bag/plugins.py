"""The explicit storage-identifier -> plugin mapping (as rosbags' DirectoryReader.STORAGE_PLUGINS)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path

from .errors import UnknownStorageError
from .storage import StoragePlugin
from .storage_mcap import McapStorage
from .storage_sqlite3 import Sqlite3Storage

STORAGE_PLUGINS: Mapping[str, Callable[[Path], StoragePlugin]] = {
    "sqlite3": Sqlite3Storage,
    "mcap": McapStorage,
}
# storage plugin of a file by its suffix (folders without metadata.yaml, single files)
STORAGE_SUFFIXES: Mapping[str, str] = {".db3": "sqlite3", ".mcap": "mcap"}


def storage_plugin(storage_id: str | None) -> Callable[[Path], StoragePlugin]:
    """The plugin class of `storage_id`; UnknownStorageError (naming the known ones) otherwise."""
    plugin = STORAGE_PLUGINS.get(storage_id or "")
    if plugin is None:
        raise UnknownStorageError(f"storage plugin {storage_id!r} is not supported "
                                  f"({', '.join(STORAGE_PLUGINS)})")
    return plugin
