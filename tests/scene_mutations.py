"""Scene files for the robustness tests: the shipped and the bad scenes as bytes, and random
mutations of them (lines deleted, duplicated, swapped; odd values and garbage inserted)."""

from __future__ import annotations

import random
import re

from ltsd.scene import scenes_dir, shipped_scenes
from paths import BAD_SCENES

ODD_VALUES = ["nan", "-nan", "inf", "-inf", "+inf", "1e400", "-1e400", "1" + "0" * 400, "-0.0", "0", "-1", "1e-320",
              "5e-324", "2147483648", "-9223372036854775808", "9223372036854775807", "99999999999999999999",
              '"text"', "''", "true", "false", "[]", "[1, 2]", "[1, 2, 3, 4]", "[nan, 1, 2]", "[inf, inf, inf]",
              "[[1, 2, 3]]", '["a", "b", "c"]', "{}", "{ a = 1 }", "{ min = [0, 0, 0] }", "1979-05-27",
              "1979-05-27T07:32:00Z", "07:32:00", "0x7fffffff", "0o777", "1_000", "[1e30, 1e30, 1e30]",
              "[0, 0, 0]", "[1e-30, 0, 0]", "[" * 60 + "]" * 60]
GARBAGE = ["[", "]", "=", '"', "'''", "[[", "]]", "\x00", "\ufeff", "é", "\\", "#", "\n[[lights]]\n", "\n[camera]\n",
           "\n[[objects]]\ntype = 'sphere'\n", "=\n=", "\t", "\r\n"]


def sources():
    """(valid shipped scenes, bad scenes) as bytes."""
    good = [(scenes_dir() / f"{n}.toml").read_bytes() for n in shipped_scenes()]
    bad = [f.read_bytes() for f in sorted(BAD_SCENES.glob("*.toml"))]
    return good, bad


def mutate(data: bytes, rng: random.Random) -> bytes:
    text = data.decode("utf-8", errors="replace")
    lines = text.split("\n")
    for _ in range(rng.choice([1, 1, 2, 3, 5])):
        op = rng.randrange(9)
        i = rng.randrange(len(lines)) if lines else 0
        if op == 0 and lines:  # delete a line
            del lines[i]
        elif op == 1 and lines:  # duplicate a line (duplicate keys, repeated tables)
            lines.insert(i, lines[i])
        elif op == 2 and len(lines) > 1:  # swap two lines
            j = rng.randrange(len(lines))
            lines[i], lines[j] = lines[j], lines[i]
        elif op == 3 and lines and "=" in lines[i]:  # replace a value
            key = lines[i].split("=", 1)[0]
            lines[i] = f"{key}= {rng.choice(ODD_VALUES)}"
        elif op == 4 and lines:  # replace a number inside a line
            nums = list(re.finditer(r"-?\d+(\.\d+)?([eE][-+]?\d+)?", lines[i]))
            if nums:
                m = rng.choice(nums)
                lines[i] = lines[i][:m.start()] + rng.choice(["nan", "inf", "-inf", "1e400", "0", "-0.0", "1e-45", "1e30", "-5",
                                                              "1" + "0" * 40]) + lines[i][m.end():]
        elif op == 5 and lines and "=" in lines[i]:  # rename a key (typo)
            key, rest = lines[i].split("=", 1)
            k = list(key.strip()) or ["x"]
            j = rng.randrange(len(k))
            k[j] = rng.choice("abcdefghijklmnopqrstuvwxyz_0")
            lines[i] = "".join(k) + " =" + rest
        elif op == 6:  # insert garbage
            pos = rng.randrange(len(lines[i]) + 1) if lines else 0
            if lines:
                lines[i] = lines[i][:pos] + rng.choice(GARBAGE) + lines[i][pos:]
        elif op == 7:  # truncate
            text = "\n".join(lines)
            lines = text[:rng.randrange(len(text) + 1)].split("\n")
        else:  # add a key somewhere
            lines.insert(i, f"{rng.choice(['g', 'N', 'size', 'radius', 'vertices', 'two_sided', 'width', 'fov', 'box', 'zzz'])} = {rng.choice(ODD_VALUES)}")
    out = "\n".join(lines).encode("utf-8", errors="surrogatepass")
    if rng.random() < 0.1:  # raw byte flips (invalid UTF-8 included)
        b = bytearray(out)
        for _ in range(rng.randrange(1, 4)):
            if b:
                b[rng.randrange(len(b))] = rng.randrange(256)
        out = bytes(b)
    return out
