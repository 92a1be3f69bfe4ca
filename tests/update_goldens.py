"""Regenerate the golden images (an explicit step; tests never write them).

    python tests/update_goldens.py            # every shipped scene at 64 x 36, N = 16
    python tests/update_goldens.py NAME ...   # only these (e.g. a new scene's)

Goldens are regression tests only: correctness comes from tests/gpu/test_render.py and the Monte
Carlo reference. Regenerate after an intended change to the shaders, scenes or tables, and say
why in the commit message.
"""

from pathlib import Path

import numpy as np

from ltsd.scene import shipped_scenes

GOLDEN_DIR = Path(__file__).parent / "golden"
SIZE = (64, 36)
N = 16


def golden_scene(name):
    import ltsd

    return ltsd.load_scene(name).with_overrides(width=SIZE[0], height=SIZE[1], N=N)


def main(names=()):
    import ltsd

    GOLDEN_DIR.mkdir(exist_ok=True)
    for name in names or shipped_scenes():
        img = ltsd.render(golden_scene(name))
        np.save(GOLDEN_DIR / f"{name}.npy", img.astype(np.float32))
        print(f"wrote {GOLDEN_DIR / name}.npy  (max {img.max():.4g})")


if __name__ == "__main__":
    import sys

    main(sys.argv[1:])
