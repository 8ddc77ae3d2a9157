"""Typed access to a parsed scenario YAML document; errors name the file, the key path and the problem."""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

from ptz_core.camera import FloatArray
from ptz_core.scenario.model import ScenarioError, ScenarioWarning


class YamlReader:
    """Typed access to a YAML mapping with errors that name the file and key path."""

    def __init__(self, source: str) -> None:
        self.source = source  # the file (or "<dict>") named in every error

    def fail(self, where: str, problem: str) -> ScenarioError:
        """The error to raise: "<source>: <where>: <problem>"."""
        return ScenarioError(f"{self.source}: {where}: {problem}")

    def warn(self, where: str, problem: str) -> None:
        """Warn (ScenarioWarning) "<source>: <where>: <problem>"; the file still loads."""
        warnings.warn(f"{self.source}: {where}: {problem}", ScenarioWarning, stacklevel=3)

    def mapping(self, value: Any, where: str, allowed: set[str] | None = None) -> dict[str, Any]:
        """``value`` as a mapping whose keys are all in ``allowed`` (a typo is an error, not ignored)."""
        if not isinstance(value, dict):
            raise self.fail(where, f"expected a mapping, got {type(value).__name__}")
        if allowed is not None:
            unknown = sorted(set(value) - allowed)
            if unknown:
                raise self.fail(where, f"unknown key(s) {unknown}; allowed: {sorted(allowed)}")
        return value

    def seq(self, value: Any, where: str) -> list[Any]:
        """``value`` as a list."""
        if not isinstance(value, list):
            raise self.fail(where, f"expected a list, got {type(value).__name__}")
        return value

    def num(
        self,
        d: dict,
        key: str,
        where: str,
        default: Any = ...,
        lo: float | None = None,
        hi: float | None = None,
        lo_open: bool = False,
    ) -> float:
        """``d[key]`` as a finite number within [lo, hi] (``lo_open``: > lo); ``default`` when absent."""
        if key not in d:
            if default is ...:
                raise self.fail(where, f"missing key '{key}'")
            return default
        v = d[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v):
            raise self.fail(f"{where}.{key}", f"expected a finite number, got {v!r}")
        v = float(v)
        if lo is not None and (v < lo or (lo_open and v <= lo)):
            raise self.fail(f"{where}.{key}", f"must be {'>' if lo_open else '>='} {lo}, got {v}")
        if hi is not None and v > hi:
            raise self.fail(f"{where}.{key}", f"must be <= {hi}, got {v}")
        return v

    def vec(self, d: dict, key: str, where: str, n: int | tuple[int, ...], default: Any = ...) -> FloatArray:
        """``d[key]`` as a flat float array of n (or any of the sizes n) finite numbers."""
        if key not in d:
            if default is ...:
                raise self.fail(where, f"missing key '{key}'")
            return default
        v = d[key]
        ns = (n,) if isinstance(n, int) else n
        try:
            arr = np.asarray(v, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise self.fail(f"{where}.{key}", f"expected a list of numbers, got {v!r}") from None
        if arr.size not in ns or not np.all(np.isfinite(arr)):
            raise self.fail(
                f"{where}.{key}", f"expected {' or '.join(map(str, ns))} finite numbers, got {v!r}"
            )
        return arr

    def string(self, d: dict, key: str, where: str, default: Any = ...) -> str:
        """``d[key]`` as a non-empty string (integers are accepted as ids)."""
        if key not in d:
            if default is ...:
                raise self.fail(where, f"missing key '{key}'")
            return default
        v = d[key]
        if not isinstance(v, (str, int)) or isinstance(v, bool) or str(v) == "":
            raise self.fail(f"{where}.{key}", f"expected a non-empty string, got {v!r}")
        return str(v)

    def boolean(self, d: dict, key: str, where: str, default: bool) -> bool:
        """``d[key]`` as true or false (no truthy strings or numbers)."""
        v = d.get(key, default)
        if not isinstance(v, bool):
            raise self.fail(f"{where}.{key}", f"expected true or false, got {v!r}")
        return v
