"""Write the test arms of this folder (run by hand: ``python tests/models/generate.py``).

Each is an arm of its own geometry class, like the vendors' files the solver must take:

``xarm_like.urdf``
    axes 2 and 3 parallel, axis 4 meeting 5, axes 5 and 6 skew (76 mm apart), written as a
    vendor writes it (``rpy="-1.5708 0 0"``, four decimals): the class of the UFactory
    xArm6 and the ABB GoFa.
``gofa_like.urdf``
    axes 2, 3 and (at q = 0) 5 parallel, 4 meeting 5, axes 5 and 6 skew (80 mm apart),
    from modified-DH rows of an ABB GoFa-sized cobot.
``hsr_rounded.urdf``
    the HSR-BR606 of the paper with every joint axis tilted by up to 1e-3° and every
    offset moved by up to 0.1 mm (fixed seed): nearly special geometry, as rounded files are.
``random_dh.urdf``
    a 6R chain of random modified-DH parameters (fixed seed): no structure at all.
``srs7.urdf``
    a 7-joint shoulder-elbow-wrist arm (axes 1, 2, 3 meet, 5, 6, 7 meet): lock joint 3
    (spherical wrist), joint 7 (spherical shoulder) or joint 4 (the elbow: then the arm
    is kinematically deficient, no complete method applies).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

import _oracle as O  # noqa: E402


def vendor_urdf(name: str, joints, tool=None) -> str:
    """URDF text with the numbers written as given (strings): joints (xyz, rpy, lower, upper)."""
    s = ['<?xml version="1.0"?>', f'<robot name="{name}">', '  <link name="base_link"/>']
    prev = "base_link"
    for i, (xyz, rpy, lo, hi) in enumerate(joints, 1):
        s.append(f'  <link name="link{i}"/>')
        s.append(f'  <joint name="joint{i}" type="revolute"><parent link="{prev}"/><child link="link{i}"/>'
                 f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="0 0 1"/>'
                 f'<limit lower="{lo}" upper="{hi}" effort="50" velocity="3.14"/></joint>')
        prev = f"link{i}"
    s.append('  <link name="tool0"/>')
    xyz, rpy = tool or ("0 0 0", "0 0 0")
    s.append(f'  <joint name="tool0_joint" type="fixed"><parent link="{prev}"/><child link="tool0"/>'
             f'<origin xyz="{xyz}" rpy="{rpy}"/></joint>')
    s.append("</robot>")
    return "\n".join(s) + "\n"


def main() -> None:
    xarm = vendor_urdf("xarm_like", [
        ("0 0 0.267", "0 0 0", "-6.2832", "6.2832"),
        ("0 0 0", "-1.5708 0 0", "-2.059", "2.0944"),
        ("0.0535 -0.2845 0", "0 0 0", "-3.927", "0.192"),
        ("0.0775 0.3425 0", "-1.5708 0 0", "-6.2832", "6.2832"),
        ("0 0 0", "1.5708 0 0", "-1.693", "3.1416"),
        ("0.076 0.097 0", "-1.5708 0 0", "-6.2832", "6.2832"),
    ], tool=("0 0 0.02", "0 0 0"))
    (HERE / "xarm_like.urdf").write_text(xarm)

    half = math.pi / 2
    rows = [(0, 0, 0.265), (0, -half, 0), (0.444, 0, 0), (0.110, -half, 0.470), (0, half, 0), (0.080, -half, 0.101)]
    lim = np.radians([180, 180, 225, 180, 180, 270])
    chain = O.Chain.from_mdh(rows, -lim, lim, tool=O.homog(p=(0, 0, 0.02)))
    (HERE / "gofa_like.urdf").write_text(O.chain_urdf(chain, "gofa_like"))

    rng = np.random.default_rng(20261219)
    dang, dlen = math.radians(1e-3), 1e-4
    rows = [(a + rng.uniform(-dlen, dlen), al + rng.uniform(-dang, dang), d + rng.uniform(-dlen, dlen))
            for a, al, d in O.HSR_ROWS]
    tilt = O.homog(O.rpy_matrix(*rng.uniform(-dang, dang, 3)), rng.uniform(-dlen, dlen, 3))
    chain = O.Chain.from_mdh(rows, O.HSR_LOWER, O.HSR_UPPER, tool=tilt)
    (HERE / "hsr_rounded.urdf").write_text(O.chain_urdf(chain, "hsr_rounded"))

    rng = np.random.default_rng(6)
    rows = [(rng.uniform(-0.4, 0.4), rng.uniform(-math.pi, math.pi), rng.uniform(-0.4, 0.4)) for _ in range(6)]
    tool = O.homog(O.random_rotation(rng), rng.uniform(-0.1, 0.1, 3))
    chain = O.Chain.from_mdh(rows, np.full(6, -math.pi), np.full(6, math.pi), tool=tool)
    (HERE / "random_dh.urdf").write_text(O.chain_urdf(chain, "random_dh"))

    rows7 = [(0, 0, 0.36), (0, -half, 0), (0, half, 0.42), (0, half, 0), (0, -half, 0.40), (0, -half, 0),
             (0, half, 0)]
    lim = np.radians([170, 120, 170, 120, 170, 120, 175])
    chain = O.Chain.from_mdh(rows7, -lim, lim, tool=O.homog(p=(0, 0, 0.126)))
    (HERE / "srs7.urdf").write_text(O.chain_urdf(chain, "srs7"))


if __name__ == "__main__":
    main()
