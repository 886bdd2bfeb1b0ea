#!/usr/bin/env python3
"""Generate geometry/tank.stl: the rectangular container of the paper's cases.

Open-top box, floor 0.1 m (x) by 0.04 m (y), walls 0.15 m high (z), floor at z = 0, corner at
the origin; metres. Each face is split into square cells of about 0.01 m (two triangles each)
so the mesh has interior edges and vertices like a CAD export. Normals point into the container.
Binary STL, deterministic: `python3 geometry/make_tank.py [output.stl]`.
"""
import struct
import sys

LX, LY, LZ = 0.1, 0.04, 0.15
CELL = 0.01


def grid(origin, u, v, nu, nv):
    """Triangles of the parallelogram origin + s*u + t*v split into nu x nv cells."""
    tris = []
    for i in range(nu):
        for j in range(nv):
            def p(a, b):
                return tuple(origin[k] + a / nu * u[k] + b / nv * v[k] for k in range(3))
            a, b, c, d = p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1)
            tris.append((a, b, c))
            tris.append((a, c, d))
    return tris


def normal(t):
    a, b, c = t
    u = [b[k] - a[k] for k in range(3)]
    v = [c[k] - a[k] for k in range(3)]
    n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
    s = sum(x * x for x in n) ** 0.5
    return [x / s for x in n]


def tank():
    n = lambda L: max(1, round(L / CELL))
    tris = []
    # floor (normal +z): u = x, v = y
    tris += grid((0, 0, 0), (LX, 0, 0), (0, LY, 0), n(LX), n(LY))
    # wall y = 0 (normal +y): u = z, v = x
    tris += grid((0, 0, 0), (0, 0, LZ), (LX, 0, 0), n(LZ), n(LX))
    # wall y = LY (normal -y): u = x, v = z
    tris += grid((0, LY, 0), (LX, 0, 0), (0, 0, LZ), n(LX), n(LZ))
    # wall x = 0 (normal +x): u = y, v = z
    tris += grid((0, 0, 0), (0, LY, 0), (0, 0, LZ), n(LY), n(LZ))
    # wall x = LX (normal -x): u = z, v = y
    tris += grid((LX, 0, 0), (0, 0, LZ), (0, LY, 0), n(LZ), n(LY))
    return tris


def write_stl(path, tris, name):
    with open(path, "wb") as f:
        f.write(name.encode().ljust(80, b"\0")[:80])
        f.write(struct.pack("<I", len(tris)))
        for t in tris:
            f.write(struct.pack("<3f", *normal(t)))
            for p in t:
                f.write(struct.pack("<3f", *p))
            f.write(b"\0\0")


if __name__ == "__main__":
    out = sys.argv[1] if len(sys.argv) > 1 else __file__.rsplit("/", 1)[0] + "/tank.stl"
    tris = tank()
    write_stl(out, tris, "wetsep tank 0.1 x 0.04 x 0.15 m, open top")
    print(f"{out}: {len(tris)} triangles")
