#!/usr/bin/env python3
"""Writes scenes/fold.obj, the cloth of scenes/fold.json: a half-closed book.

A rows x cols sheet (spacing 0.02 m, triangulated as drape's grids are: two triangles
per quad, (a, b, e) and (a, e, d)) whose columns 0 .. hinge lie flat just above the
floor (y = thickness + 2 mm) and whose columns past the hinge rise back over them at
ALPHA degrees; the upper part is shorter, so under gravity it falls onto the lower part
and the sheet folds onto itself. tests/test_cloth_self_collision.cpp (folded_sheet)
builds the same shape, smaller, for the fast suite.

    scripts/make-fold-mesh.py > scenes/fold.obj
"""
import math

ROWS, COLS, HINGE, ALPHA = 20, 31, 16, 45.0
SPACING, THICKNESS = 0.02, 0.02

y0 = THICKNESS + 0.002
a = math.radians(ALPHA)
print(f"# scenes/fold.json's cloth: {ROWS} x {COLS} sheet folded at column {HINGE}, "
      f"the upper part {ALPHA:g} degrees above the lower (scripts/make-fold-mesh.py)")
for r in range(ROWS):
    z = (r - 0.5 * (ROWS - 1)) * SPACING
    for c in range(COLS):
        s = (c - HINGE) * SPACING  # signed distance from the hinge
        x, y = (s, y0) if c <= HINGE else (-s * math.cos(a), y0 + s * math.sin(a))
        print(f"v {x:.6f} {y:.6f} {z:.6f}")
for r in range(ROWS - 1):
    for c in range(COLS - 1):
        v = r * COLS + c + 1  # OBJ indices start at 1
        print(f"f {v} {v + 1} {v + COLS + 1}")
        print(f"f {v} {v + COLS + 1} {v + COLS}")
