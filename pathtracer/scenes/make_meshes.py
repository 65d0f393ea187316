#!/usr/bin/python3
"""Writes the OBJ meshes the shipped scenes use (pathtracer/scenes/*.obj), deterministically:

    torus.obj   a torus of major radius 1 and minor radius 0.35 around the origin, its axis (y) tilted
                by 35 degrees about x towards +z, 32 x 12 quads as 768 triangles

Run it again after changing a mesh:

    pathtracer/scenes/make_meshes.py            # rewrites pathtracer/scenes/*.obj

Coordinates are written with 6 decimals, so that a libm whose sin and cos differ in the last bit
still writes the same file. Faces are counter-clockwise seen from outside (the renderer's outward
side, docs/SCENES.md).
"""

import math
import pathlib

HERE = pathlib.Path(__file__).resolve().parent


def torus(major=1.0, minor=0.35, around=32, across=12, tilt_deg=35.0):
    """Vertices and triangles (1-based, OBJ's) of a torus around the y axis, tilted about x."""
    tilt = math.radians(tilt_deg)
    vertices = []
    for i in range(around):
        u = 2 * math.pi * i / around
        for j in range(across):
            v = 2 * math.pi * j / across
            # A circle of radius `minor` in the plane through y and the direction u, at distance `major`.
            ring = major + minor * math.cos(v)
            x, y, z = ring * math.cos(u), minor * math.sin(v), ring * math.sin(u)
            # Tilt about x: y towards +z.
            vertices.append((x, y * math.cos(tilt) - z * math.sin(tilt), y * math.sin(tilt) + z * math.cos(tilt)))
    faces = []
    for i in range(around):
        for j in range(across):
            a = i * across + j
            b = ((i + 1) % around) * across + j
            c = ((i + 1) % around) * across + (j + 1) % across
            d = i * across + (j + 1) % across
            # (a, d, c, b) is counter-clockwise seen from outside: u grows about -y, v outwards then up.
            faces.append((a + 1, d + 1, c + 1))
            faces.append((a + 1, c + 1, b + 1))
    return vertices, faces


def write_obj(path, comment, vertices, faces):
    lines = [f"# {comment}", "# Written by pathtracer/scenes/make_meshes.py; do not edit."]
    lines += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in vertices]
    lines += [f"f {a} {b} {c}" for a, b, c in faces]
    path.write_text("\n".join(lines) + "\n")


def main():
    vertices, faces = torus()
    write_obj(HERE / "torus.obj", "A torus, R = 1, r = 0.35, axis y tilted 35 degrees about x; 768 triangles.",
              vertices, faces)


if __name__ == "__main__":
    main()
