#!/usr/bin/env python3
"""Generate geometry/bench_box.stl: the closed 0.1 x 0.05 x 0.2 m box of the peer DEM baseline
(../shared/peers/dem/in.liggghts_box uses six primitive planes there). Corner at the origin,
metres, 12 triangles, normals into the box. Deterministic: `python3 geometry/make_bench_box.py`.
"""
import struct
import sys

LX, LY, LZ = 0.1, 0.05, 0.2


def quads():
    P = lambda i, j, k: (i * LX, j * LY, k * LZ)
    # each quad counter-clockwise seen from inside the box
    return [
        (P(0, 0, 0), P(1, 0, 0), P(1, 1, 0), P(0, 1, 0)),  # floor, normal +z
        (P(0, 0, 1), P(0, 1, 1), P(1, 1, 1), P(1, 0, 1)),  # lid, normal -z
        (P(0, 0, 0), P(0, 0, 1), P(1, 0, 1), P(1, 0, 0)),  # y = 0, normal +y
        (P(0, 1, 0), P(1, 1, 0), P(1, 1, 1), P(0, 1, 1)),  # y = LY, normal -y
        (P(0, 0, 0), P(0, 1, 0), P(0, 1, 1), P(0, 0, 1)),  # x = 0, normal +x
        (P(1, 0, 0), P(1, 0, 1), P(1, 1, 1), P(1, 1, 0)),  # x = LX, normal -x
    ]


def normal(a, b, c):
    u = [b[k] - a[k] for k in range(3)]
    v = [c[k] - a[k] for k in range(3)]
    n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
    s = sum(x * x for x in n) ** 0.5
    return [x / s for x in n]


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else __file__.rsplit("/", 1)[0] + "/bench_box.stl"
    tris = []
    for a, b, c, d in quads():
        tris += [(a, b, c), (a, c, d)]
    with open(out, "wb") as f:
        f.write(b"wetsep bench box 0.1 x 0.05 x 0.2 m".ljust(80, b"\0"))
        f.write(struct.pack("<I", len(tris)))
        for t in tris:
            f.write(struct.pack("<3f", *normal(*t)))
            for p in t:
                f.write(struct.pack("<3f", *p))
            f.write(b"\0\0")
    print(f"{out}: {len(tris)} triangles")


if __name__ == "__main__":
    main()
