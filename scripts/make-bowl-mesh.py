#!/usr/bin/env python3
"""Writes scenes/mesh_bowl.obj, the collider of scenes/mesh_bowl.json: an open bowl.

The lower half of a sphere of radius R centred at (0, R, 0): its floor touches y = 0 and
its rim is the circle of radius R at y = R. RINGS latitude rings from the pole to the
rim, SEGMENTS around; a fan of triangles at the pole, two triangles per quad elsewhere,
wound counter-clockwise seen from inside the bowl (the side the particles land on).

    scripts/make-bowl-mesh.py > scenes/mesh_bowl.obj
"""
import math

R, RINGS, SEGMENTS = 0.3, 12, 32

print(f"# scenes/mesh_bowl.json's bowl: the lower half of a sphere of radius {R} centred at "
      f"(0, {R}, 0), {RINGS} rings x {SEGMENTS} segments (scripts/make-bowl-mesh.py)")
print(f"v 0 0 0")  # the pole, vertex 1
for ring in range(1, RINGS + 1):
    theta = 0.5 * math.pi * ring / RINGS  # from the pole (0) to the rim (pi / 2)
    for seg in range(SEGMENTS):
        phi = 2 * math.pi * seg / SEGMENTS
        x, z = R * math.sin(theta) * math.cos(phi), R * math.sin(theta) * math.sin(phi)
        print(f"v {x:.6f} {R - R * math.cos(theta):.6f} {z:.6f}")


def vertex(ring, seg):  # OBJ indices start at 1; ring 0 is the pole
    return 1 if ring == 0 else 2 + (ring - 1) * SEGMENTS + seg % SEGMENTS


for seg in range(SEGMENTS):
    print(f"f {vertex(0, 0)} {vertex(1, seg + 1)} {vertex(1, seg)}")
for ring in range(1, RINGS):
    for seg in range(SEGMENTS):
        a, b = vertex(ring, seg), vertex(ring, seg + 1)
        c, d = vertex(ring + 1, seg + 1), vertex(ring + 1, seg)
        print(f"f {a} {b} {c}")
        print(f"f {a} {c} {d}")
