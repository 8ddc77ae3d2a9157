"""Deterministic pseudo-random filling of any ROS 2 message, for round-trip tests of interfaces."""

from __future__ import annotations

import importlib
import random
from typing import Any

from rosidl_parser.definition import (
    AbstractNestedType,
    AbstractString,
    AbstractWString,
    Array,
    BasicType,
    BoundedSequence,
    NamespacedType,
)

_INT_BITS = {"int8": 8, "int16": 16, "int32": 32, "int64": 64,
             "uint8": 8, "uint16": 16, "uint32": 32, "uint64": 64}


def message_class(namespaced: NamespacedType) -> type:
    """The Python class of a rosidl NamespacedType (e.g. geometry_msgs/msg/Point)."""
    module = importlib.import_module(".".join(namespaced.namespaces))
    return getattr(module, namespaced.name)


def _basic(typename: str, rng: random.Random) -> Any:
    if typename in ("float", "double"):
        if typename == "float":  # exactly representable in float32, so equality survives the wire
            return rng.randrange(-80000, 80000) / 64.0
        return rng.uniform(-1e3, 1e3)
    if typename == "boolean":
        return rng.random() < 0.5
    if typename in ("octet", "byte"):
        return bytes([rng.randrange(256)])
    if typename in ("char",):
        return rng.randrange(128)
    bits = _INT_BITS[typename]
    if typename.startswith("u"):
        return rng.randrange(0, 2**bits)
    return rng.randrange(-(2 ** (bits - 1)), 2 ** (bits - 1))


def _value(slot: Any, rng: random.Random) -> Any:
    if isinstance(slot, AbstractNestedType):
        if isinstance(slot, Array):
            n = slot.size
        else:
            n = rng.randrange(0, 4)
            if isinstance(slot, BoundedSequence):
                n = min(n, slot.maximum_size)
        items = [_value(slot.value_type, rng) for _ in range(n)]
        if isinstance(slot.value_type, BasicType) and slot.value_type.typename in ("octet", "byte"):
            return [b for b in items]
        return items
    if isinstance(slot, (AbstractString, AbstractWString)):
        alphabet = "abcdefghijklmnopqrstuvwxyz0123456789-_"
        return "".join(rng.choice(alphabet) for _ in range(rng.randrange(1, 12)))
    if isinstance(slot, NamespacedType):
        return fill(message_class(slot)(), rng)
    if isinstance(slot, BasicType):
        return _basic(slot.typename, rng)
    raise TypeError(f"unsupported slot type {slot!r}")


def fill(msg: Any, rng: random.Random) -> Any:
    """Set every field of `msg` (recursively) to pseudo-random values drawn from `rng`; return it."""
    for name, slot in zip(msg.get_fields_and_field_types(), msg.SLOT_TYPES, strict=True):
        if name == "nanosec":
            setattr(msg, name, rng.randrange(0, 1_000_000_000))
            continue
        setattr(msg, name, _value(slot, rng))
    return msg


def filled(msg_class: type, seed: int) -> Any:
    """A new instance of `msg_class` filled from `random.Random(seed)`."""
    return fill(msg_class(), random.Random(seed))


def all_ptz_message_classes() -> list[type]:
    """Every message type ptz_msgs defines (found from the package's msg module)."""
    import ptz_msgs.msg as m

    return sorted((getattr(m, n) for n in dir(m)
                   if not n.startswith("_") and isinstance(getattr(m, n), type)
                   and hasattr(getattr(m, n), "SLOT_TYPES")), key=lambda c: c.__name__)
