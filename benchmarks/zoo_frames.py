"""Where the community robot files' usual tip frames lie relative to the zoo robots' tip frames.

For each zoo robot modelled on a community file, and each frame F of that file, the offset
E = fk_zoo(q)^-1 @ B^-1 @ T_file(F, q) (B the file's base frame in the zoo's base frame) is computed at
200 random configurations within the zoo's limits; it is printed with its spread (the largest
difference from the first), which is ~1e-16 where E is one fixed transform. These are the figures
`beekin robots --show NAME` prints (robot/zoo.py, COMMUNITY_FRAMES).

    .venv/bin/python benchmarks/zoo_frames.py
"""

from __future__ import annotations

from importlib import metadata
from pathlib import Path

import numpy as np

import beekin
from beekin.orientation import matrix_to_rpy
from beekin.robot.zoo import COMMUNITY_FRAMES


def _file(spec: str) -> Path:
    package, _, rest = spec.partition(":")
    return Path(metadata.distribution(package).locate_file(rest))


def measure(zoo_name: str, count: int = 200, seed: int = 0):
    zoo = beekin.load_robot(zoo_name)
    entry = COMMUNITY_FRAMES[zoo_name]
    path = _file(entry["file"])
    rng = np.random.default_rng(seed)
    qs = zoo.lower + rng.random((count, zoo.dof)) * (zoo.upper - zoo.lower)
    rows = []
    for frame, stated in entry["frames"].items():
        chain = beekin.load_robot(f"{path}:{entry['base']}:{frame}")
        offsets = [np.linalg.solve(beekin.fk(zoo, q), np.linalg.solve(entry["base_in_zoo"], beekin.fk(chain, q)))
                   for q in qs]
        spread = max(float(np.abs(e - offsets[0]).max()) for e in offsets)
        rows.append((frame, offsets[0], spread, float(np.abs(offsets[0] - stated).max())))
    return path, rows


def main() -> None:
    for name in COMMUNITY_FRAMES:
        path, rows = measure(name)
        print(f"{name}: {path}")
        for frame, e, spread, stated in rows:
            xyz = " ".join(f"{v:.6g}" for v in e[:3, 3] + 0.0)
            rpy = " ".join(f"{v:.6g}" for v in np.rad2deg(matrix_to_rpy(e[:3, :3])) + 0.0)
            print(f"  {frame:18s} xyz [m] {xyz:32s} rpy [deg] {rpy:24s} spread {spread:.1e}, "
                  f"from the stated offset {stated:.1e}")


if __name__ == "__main__":
    main()
