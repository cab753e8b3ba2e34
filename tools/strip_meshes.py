#!/usr/bin/env python3
"""Copy the Panda benchmark URDF from example-robot-data into robots/, without its mesh geometry.

    /work/pyenv/bin/python tools/strip_meshes.py
    # any venv with `pip install pin==4.1.0 example-robot-data==6.0.0`

Writes robots/panda.urdf. Every <visual> or <collision> element whose geometry is a <mesh> is
removed; everything else (links, inertials, joints, limits, the primitive boxes/cylinders,
comments, even the number formatting) is kept byte for byte, and one comment after the XML
declaration records where the file came from. The script then loads both files, original and
stripped, with Pinocchio and checks that the models are identical (inertias, joint placements,
axes, limits), so nothing but meshes went away. Origin and licence: robots/THIRD_PARTY.md.

Only models whose licence allows modified copies belong in MODELS: Panda is Apache-2.0. TALOS
(talos_reduced.urdf) is deliberately not copied: its header says CC BY-NC-ND 3.0, which forbids
modified copies; robots/humanoid38.urdf (tools/make_humanoid.py) is the humanoid benchmark instead.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

MODELS = {
    # output name: (path under example-robot-data/robots, upstream)
    "panda.urdf": ("panda_description/urdf/panda.urdf", "franka_ros/franka_description"),
}

ELEMENT = re.compile(r"[ \t]*<(visual|collision)\b[^>]*>.*?</\1>[ \t]*\n", re.DOTALL)


def erd_robots() -> Path:
    """The robots/ folder of the example-robot-data wheel (data only, no Python module)."""
    import sysconfig

    path = Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
    if not path.is_dir():
        sys.exit(f"{path}: not found; `pip install example-robot-data==6.0.0` in this venv")
    return path


def strip(text: str) -> tuple[str, int]:
    removed = 0

    def drop(m: re.Match) -> str:
        nonlocal removed
        if "<mesh" in m.group(0):
            removed += 1
            return ""
        return m.group(0)

    return ELEMENT.sub(drop, text), removed


def same_model(a: str, b: str) -> None:
    import numpy as np
    import pinocchio as pin

    ma, mb = pin.buildModelFromUrdf(a), pin.buildModelFromUrdf(b)
    assert list(ma.names) == list(mb.names) and [f.name for f in ma.frames] == [f.name for f in mb.frames]
    for x, y in zip(ma.inertias, mb.inertias):
        assert np.array_equal(x.toDynamicParameters(), y.toDynamicParameters())
    for x, y in zip(ma.jointPlacements, mb.jointPlacements):
        assert np.array_equal(x.homogeneous, y.homogeneous)
    for x, y in zip(ma.frames, mb.frames):
        assert np.array_equal(x.placement.homogeneous, y.placement.homogeneous)
    for f in ("lowerPositionLimit", "upperPositionLimit", "effortLimit", "velocityLimit"):
        assert np.array_equal(getattr(ma, f), getattr(mb, f)), f
    assert [str(j) for j in ma.joints] == [str(j) for j in mb.joints]


def main() -> int:
    src_root = erd_robots()
    for out_name, (rel, upstream) in MODELS.items():
        src = src_root / rel
        text = src.read_text()
        stripped, n = strip(text)
        if "<mesh" in stripped:
            sys.exit(f"{src}: a <mesh> outside <visual>/<collision> survived")
        note = (f"<!-- gid: a copy of example-robot-data 6.0.0 robots/{rel}\n"
                f"     (upstream: {upstream}) with its {n} mesh <visual>/<collision>\n"
                f"     elements removed by tools/strip_meshes.py; nothing else changed.\n"
                f"     Origin and licence: robots/THIRD_PARTY.md. -->\n")
        head, sep, rest = stripped.partition("?>\n")
        out_text = head + sep + note + rest if sep else note + stripped
        out = ROOT / "robots" / out_name
        out.write_text(out_text)
        same_model(str(src), str(out))
        print(f"{out.relative_to(ROOT)}: {n} mesh elements removed, {len(text)} -> {len(out_text)} bytes, "
              f"Pinocchio model identical to the original")
    return 0


if __name__ == "__main__":
    sys.exit(main())
