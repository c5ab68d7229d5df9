"""Writes torus.stl, the mesh of the STL example: a ring of major radius 3
and minor radius 1.2 (mesh units), 24 x 12 facets, binary STL."""
import math, struct

NU, NV, R, r = 24, 12, 3.0, 1.2

def p(i, j):
    u, v = 2 * math.pi * (i % NU) / NU, 2 * math.pi * (j % NV) / NV
    w = R + r * math.cos(v)
    return (w * math.cos(u), w * math.sin(u), r * math.sin(v))

tris = []
for i in range(NU):
    for j in range(NV):
        a, b, c, d = p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1)
        tris += [(a, b, c), (a, c, d)]
with open("torus.stl", "wb") as f:
    f.write(b"voxpack example torus".ljust(80, b" "))
    f.write(struct.pack("<I", len(tris)))
    for t in tris:
        f.write(struct.pack("<3f", 0, 0, 0))
        for v in t:
            f.write(struct.pack("<3f", *v))
        f.write(b"\0\0")
