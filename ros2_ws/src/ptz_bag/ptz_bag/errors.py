"""Every error ptz_bag raises (one module, as rosbags keeps its errors)."""

from __future__ import annotations


class BagError(Exception):
    """The bag cannot be opened at all (nothing to play), or a message cannot be read any more."""


class UnknownStorageError(BagError):
    """A storage identifier no plugin of STORAGE_PLUGINS reads."""


class QosError(ValueError):
    """An offered_qos_profiles value (or a QoS override) that cannot be parsed."""
