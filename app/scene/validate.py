"""Validation context for scene files: every failure is a SceneError naming the file, the TOML key
path, the bad value and what is allowed; unknown keys get a "did you mean"."""

from __future__ import annotations

import difflib
import math

import numpy as np

from ltsd.scene.limits import COORD_MAX


class SceneError(ValueError):
    """Bad scene input; the message names the file, key path, value and the allowed range."""


class GClampWarning(UserWarning):
    """The scene's g lies beyond the LTSD table's g_max; the table lookup clamps it."""


class _V:
    """Validation context: the file name and a key path, for messages."""

    def __init__(self, source: str, path: str = ""):
        self.source, self.path = source, path

    def at(self, key) -> "_V":
        if isinstance(key, int):
            return _V(self.source, f"{self.path}[{key}]")
        return _V(self.source, f"{self.path}.{key}" if self.path else str(key))

    def fail(self, msg: str):
        raise SceneError(f"{self.source}: {self.path or '<top level>'}: {msg}")

    def table(self, d, allowed: dict) -> dict:
        """Check a TOML table: a dict whose keys are known. allowed: key -> required?"""
        if not isinstance(d, dict):
            self.fail(f"expected a table, got {_show(d)}")
        for k in d:
            if k not in allowed:
                close = difflib.get_close_matches(k, list(allowed), n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                self.at(k).fail(f"unknown key{hint}; allowed keys: {', '.join(sorted(allowed))}")
        for k, req in allowed.items():
            if req and k not in d:
                self.at(k).fail(f"missing required key; required keys here: {', '.join(sorted(a for a, r in allowed.items() if r))}")
        return d

    def number(self, x, lo=-math.inf, hi=math.inf, *, lo_open=False, hi_open=False) -> float:
        rng = f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"
        if isinstance(x, bool) or not isinstance(x, (int, float)):
            self.fail(f"expected a number, got {_show(x)}; allowed {rng}")
        try:
            xf = float(x)
        except OverflowError:  # TOML integers have no size limit
            self.fail(f"{_show(x)} is too large for a floating-point number; allowed {rng}")
        if not math.isfinite(xf):
            self.fail(f"must be a finite number, got {xf}; allowed {rng}")
        if xf < lo or xf > hi or (lo_open and xf == lo) or (hi_open and xf == hi):
            self.fail(f"{xf:g} is out of range; allowed {rng}")
        return xf

    def integer(self, x, lo, hi) -> int:
        if isinstance(x, bool) or not isinstance(x, int):
            self.fail(f"expected an integer, got {_show(x)}")
        if not lo <= x <= hi:
            self.fail(f"{x} is out of range; allowed [{lo}, {hi}]")
        return int(x)

    def vec3(self, x, lo=-math.inf, hi=math.inf, *, scalar_ok=False) -> np.ndarray:
        if scalar_ok and isinstance(x, (int, float)) and not isinstance(x, bool):
            return np.full(3, self.number(x, lo, hi))
        if not isinstance(x, list) or len(x) != 3:
            self.fail(f"expected a list of 3 numbers{' or one number' if scalar_ok else ''}, got {_show(x)}")
        return np.array([self.at(i).number(v, lo, hi) for i, v in enumerate(x)])

    def point(self, x) -> np.ndarray:
        """A position: 3 numbers within +-COORD_MAX (float32 keeps them meaningful)."""
        return self.vec3(x, -COORD_MAX, COORD_MAX)

    def required(self, d: dict, key: str):
        if key not in d:
            self.at(key).fail("missing required key")
        return d[key]

    def string(self, x) -> str:
        if not isinstance(x, str):
            self.fail(f"expected a string, got {_show(x)}")
        return x

    def choice(self, x, options) -> str:
        if not isinstance(x, str) or x not in options:
            close = difflib.get_close_matches(str(x), options, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            self.fail(f"{_show(x)} is not allowed{hint}; choose one of {', '.join(options)}")
        return x

    def boolean(self, x) -> bool:
        if not isinstance(x, bool):
            self.fail(f"expected true or false, got {_show(x)}")
        return x

    def unit(self, x) -> np.ndarray:
        v = self.vec3(x)
        m = np.abs(v).max()
        if m == 0.0:
            self.fail(f"direction must be non-zero, got {_show(x)}")
        v = v / m  # scale first: |v| of [1e300, 1e300, 0] would overflow
        return v / np.linalg.norm(v)


def _show(x) -> str:
    s = repr(x)
    return s if len(s) <= 60 else s[:57] + "..."
