#!/usr/bin/env python3
"""Writes the two meshes of scenes/garment_drape.json: the body and the poncho.

body (scenes/garment_body.obj): a headed torso, hips to crown, as ONE closed surface: a
stack of superellipse rings |x/a|^n + |z/b|^n = 1 (a across the shoulders, b front to
back, n = 2 round at the neck and head, up to 2.6 boxier at the shoulders) whose
half-widths follow a Catmull-Rom profile through the control points of PROFILE, closed by
a pole at the bottom and one at the crown. Why one stacked surface and not capsules and
ellipsoids joined: a union of primitives needs a boolean (CSG) step to become watertight,
and a stack of rings is closed and outward-wound by construction; the price is no arms
(the poncho hangs over where they would be).

poncho (scenes/garment_poncho.obj): the garment, a SPACING grid sheet PONCHO_X wide (x,
over the shoulders) and PONCHO_Z long (z, front to back) with the grid's vertices
within HOLE of the centre removed (a neck hole), flat at height PONCHO_Y, so that the
neck stands through the hole and the sheet falls a few centimetres onto the shoulders.
Triangulated as drape's grids are (two triangles per quad, (a, b, e) and (a, e, d));
faces with a removed corner are dropped and only used vertices are written. Why an OBJ
and not a `grid` cloth: a grid has no hole, and a sheet without one would tent over the
head instead of hanging from the shoulders.

The script checks what the scene relies on before writing: the body is closed (every
edge in exactly two triangles, once in each direction, so consistently wound), its
signed volume is positive (outward normals), and the poncho's vertices all lie outside
the body and above it, with room for the cloth's thickness.

    scripts/make-garment-meshes.py scenes/   # writes garment_body.obj, garment_poncho.obj
"""
import math
import pathlib
import sys

# Body profile, bottom to top: (y, a, b, n) in metres; the first and last are the poles.
PROFILE = [
    (0.86, 0.000, 0.000, 2.0),  # bottom pole (below the hips)
    (0.88, 0.120, 0.085, 2.2),
    (0.93, 0.165, 0.110, 2.4),  # hips
    (1.02, 0.170, 0.115, 2.4),
    (1.12, 0.140, 0.100, 2.3),  # waist
    (1.25, 0.165, 0.120, 2.4),  # chest
    (1.36, 0.195, 0.115, 2.6),
    (1.42, 0.205, 0.105, 2.6),  # shoulders
    (1.465, 0.170, 0.090, 2.4),
    (1.495, 0.100, 0.070, 2.2),  # the shoulders' slope up to the neck
    (1.52, 0.058, 0.056, 2.0),  # neck
    (1.58, 0.052, 0.052, 2.0),
    (1.62, 0.070, 0.080, 2.0),  # chin
    (1.69, 0.082, 0.098, 2.0),  # head
    (1.76, 0.072, 0.085, 2.0),
    (1.80, 0.000, 0.000, 2.0),  # crown pole
]
SECTORS = 40  # vertices per ring
RING_STEP = 0.02  # m between rings along the profile, about

PONCHO_X, PONCHO_Z, SPACING = 0.70, 1.00, 0.025
PONCHO_Y, HOLE = 1.53, 0.085
CLOTH_THICKNESS = 0.01  # the scene's cloth thickness: the vertices' contact radius


def catmull_rom(p0, p1, p2, p3, u):
    return tuple(0.5 * (2 * b + (c - a) * u + (2 * a - 5 * b + 4 * c - d) * u * u + (3 * b - a - 3 * c + d) * u ** 3)
                 for a, b, c, d in zip(p0, p1, p2, p3))


def profile_samples():
    """(y, a, b, n) rings between the poles, about RING_STEP apart along the profile."""
    pts = [PROFILE[0]] + PROFILE + [PROFILE[-1]]
    rings = []
    for k in range(1, len(pts) - 2):
        p0, p1, p2, p3 = pts[k - 1], pts[k], pts[k + 1], pts[k + 2]
        length = math.hypot(p2[0] - p1[0], max(abs(p2[1] - p1[1]), abs(p2[2] - p1[2])))
        steps = max(1, math.ceil(length / RING_STEP))
        for s in range(steps):
            # Height linear (so the rings always rise), the widths and exponent smooth.
            u = s / steps
            rings.append((p1[0] + u * (p2[0] - p1[0]),) + catmull_rom(p0[1:], p1[1:], p2[1:], p3[1:], u))
    rings = rings[1:]  # the first sample is the bottom pole itself
    for lower, upper in zip(rings, rings[1:]):
        assert upper[0] > lower[0], "profile must rise monotonically"
    assert all(r[1] > 1e-3 and r[2] > 1e-3 for r in rings), "a ring collapsed"
    return rings


def superellipse(a, b, n, theta):
    c, s = math.cos(theta), math.sin(theta)
    return (a * math.copysign(abs(c) ** (2 / n), c), b * math.copysign(abs(s) ** (2 / n), s))


def body():
    rings = profile_samples()
    verts = [(0.0, PROFILE[0][0], 0.0)]
    for y, a, b, n in rings:
        for j in range(SECTORS):
            x, z = superellipse(a, b, n, 2 * math.pi * j / SECTORS)
            verts.append((x, y, z))
    verts.append((0.0, PROFILE[-1][0], 0.0))
    top = len(verts) - 1
    ring = lambda k, j: 1 + k * SECTORS + j % SECTORS  # 0-based vertex index
    faces = []
    # Seen from outside, counter-clockwise: theta runs from +x towards +z, i.e. clockwise
    # seen from above, so each quad goes (lower j, upper j, upper j+1, lower j+1).
    for j in range(SECTORS):
        faces.append((0, ring(0, j), ring(0, j + 1)))
        for k in range(len(rings) - 1):
            faces.append((ring(k, j), ring(k + 1, j), ring(k + 1, j + 1)))
            faces.append((ring(k, j), ring(k + 1, j + 1), ring(k, j + 1)))
        last = len(rings) - 1
        faces.append((ring(last, j), top, ring(last, j + 1)))
    return verts, faces, rings


def check_closed_and_outward(verts, faces):
    directed = {}
    for f in faces:
        for e in ((f[0], f[1]), (f[1], f[2]), (f[2], f[0])):
            assert e not in directed, f"edge {e} twice in one direction: inconsistent winding"
            directed[e] = True
    for a, b in directed:
        assert (b, a) in directed, f"edge {(a, b)} has one triangle: not closed"
    volume = 0.0
    for i, j, k in faces:
        (ax, ay, az), (bx, by, bz), (cx, cy, cz) = verts[i], verts[j], verts[k]
        volume += (ax * (by * cz - bz * cy) - ay * (bx * cz - bz * cx) + az * (bx * cy - by * cx)) / 6
    assert volume > 0, f"signed volume {volume}: normals point inward"
    return volume


def poncho():
    cols = round(PONCHO_X / SPACING) + 1
    rows = round(PONCHO_Z / SPACING) + 1
    grid = {}
    for r in range(rows):
        for c in range(cols):
            x = (c - 0.5 * (cols - 1)) * SPACING
            z = (r - 0.5 * (rows - 1)) * SPACING
            if math.hypot(x, z) > HOLE:
                grid[(r, c)] = (x, PONCHO_Y, z)
    faces = []
    for r in range(rows - 1):
        for c in range(cols - 1):
            a, b, e, d = (r, c), (r, c + 1), (r + 1, c + 1), (r + 1, c)
            for tri in ((a, b, e), (a, e, d)):
                if all(v in grid for v in tri):
                    faces.append(tri)
    used = sorted({v for f in faces for v in f})  # row-major order
    index = {v: i for i, v in enumerate(used)}
    return [grid[v] for v in used], [tuple(index[v] for v in f) for f in faces], rows, cols


def ring_at(rings, y):
    """The body's half-widths (a, b, n) at height y (linear between rings), or None above or below."""
    for lower, upper in zip(rings, rings[1:]):
        if lower[0] <= y <= upper[0]:
            u = (y - lower[0]) / (upper[0] - lower[0])
            return tuple(p + u * (q - p) for p, q in zip(lower[1:], upper[1:]))
    return None


def check_poncho_clear_of_body(cloth, rings):
    lowest_clearance = math.inf
    for x, y, z in cloth:
        section = ring_at(rings, y)
        assert section is not None, "the poncho starts beside the neck, within the body's height"
        a, b, n = section
        # (|x/a|^n + |z/b|^n)^(1/n) > 1 outside the superellipse; scaled by the smaller half-width
        # it is a lower bound on the gap for these nearly round sections.
        gap = ((abs(x / a) ** n + abs(z / b) ** n) ** (1 / n) - 1) * min(a, b)
        lowest_clearance = min(lowest_clearance, gap)
    assert lowest_clearance > CLOTH_THICKNESS, f"a poncho vertex is {lowest_clearance} m from the neck"
    shoulders = max(y for y, a, b, n in rings if a > HOLE + SPACING)
    assert PONCHO_Y > shoulders + CLOTH_THICKNESS, "the poncho must start above the shoulders"
    return lowest_clearance, shoulders


def write_obj(path, header, verts, faces):
    with open(path, "w") as out:
        out.write("".join(f"# {line}\n" for line in header))
        for x, y, z in verts:
            out.write(f"v {x:.6f} {y:.6f} {z:.6f}\n")
        for f in faces:
            out.write("f " + " ".join(str(i + 1) for i in f) + "\n")  # OBJ indices start at 1


def main():
    if len(sys.argv) != 2 or not pathlib.Path(sys.argv[1]).is_dir():
        sys.exit("usage: make-garment-meshes.py OUTPUT_DIR   (an existing folder, e.g. scenes/)")
    out = pathlib.Path(sys.argv[1])
    verts, faces, rings = body()
    volume = check_closed_and_outward(verts, faces)
    cloth, cloth_faces, rows, cols = poncho()
    clearance, shoulders = check_poncho_clear_of_body(cloth, rings)
    write_obj(out / "garment_body.obj",
              [f"scenes/garment_drape.json's body: a closed torso with neck and head, {len(verts)} vertices, "
               f"{len(faces)} triangles, volume {volume:.4f} m^3 (scripts/make-garment-meshes.py)"], verts, faces)
    write_obj(out / "garment_poncho.obj",
              [f"scenes/garment_drape.json's cloth: a {rows} x {cols} grid poncho, spacing {SPACING} m, "
               f"neck hole {HOLE} m, {len(cloth)} vertices, {len(cloth_faces)} triangles "
               f"(scripts/make-garment-meshes.py)"], cloth, cloth_faces)
    print(f"body: {len(verts)} vertices, {len(faces)} triangles, closed, volume {volume:.4f} m^3; "
          f"poncho: {len(cloth)} vertices, {len(cloth_faces)} triangles, {clearance * 1000:.1f} mm from the neck, "
          f"{(PONCHO_Y - shoulders) * 1000:.0f} mm above the shoulders' top ring")


if __name__ == "__main__":
    main()
