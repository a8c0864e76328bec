#!/usr/bin/python3
"""camera_check.py MESH MASK.png AZIMUTH POLAR RADIUS [OWN.png]: does MASK show MESH from that view?

The project's independent statement of the painting camera (docs/METHOD.md section 3), used by
tests/render/camera_check_test.cpp against the renderer's masks. The mesh (OFF or OBJ) is put in
the painter's frame here (minus its vertex mean, largest vertex norm 0.6, then +0.25 in y) and
seen from eye = r (sin p sin a, cos p, sin p cos a) (a = azimuth, p = polar angle from +Y),
looking at (0, 0.25, 0) with +Y up and a 60 degree vertical field of view, through OpenGL's
look-at and perspective matrices; pixel rows run downwards. Prints the intersection over union
of its silhouette with MASK (white = object) and exits 1 when it is below 0.97 or when the
silhouette turned upside down or mirrored fits MASK better. OWN.png saves the silhouette.
"""
import os
import sys

import numpy as np
from PIL import Image

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from mesh_text import read_positions_and_triangles  # noqa: E402

MIN_IOU = 0.97
FOV_DEG = 60.0
LOOK_AT = np.array([0.0, 0.25, 0.0])


def painter_frame(positions):
    centred = positions - positions.mean(axis=0)
    placed = centred * (0.6 / np.linalg.norm(centred, axis=1).max())
    placed[:, 1] += 0.25
    return placed


def look_at(eye, target, up):
    forward = (target - eye) / np.linalg.norm(target - eye)
    side = np.cross(forward, up)
    side = side / np.linalg.norm(side) if np.linalg.norm(side) > 1e-6 else np.array([1.0, 0.0, 0.0])
    true_up = np.cross(side, forward)
    view = np.eye(4)
    view[0, :3], view[1, :3], view[2, :3] = side, true_up, -forward
    view[:3, 3] = -view[:3, :3] @ eye
    return view


def perspective(fov_deg, aspect, near=0.01, far=100.0):
    f = 1.0 / np.tan(np.radians(fov_deg) / 2)
    return np.array([[f / aspect, 0, 0, 0], [0, f, 0, 0],
                     [0, 0, (far + near) / (near - far), 2 * far * near / (near - far)], [0, 0, -1, 0]])


def silhouette(positions, triangles, azimuth, polar, radius, width, height):
    a, p = np.radians(azimuth), np.radians(polar)
    eye = radius * np.array([np.sin(p) * np.sin(a), np.cos(p), np.sin(p) * np.cos(a)])
    clip = np.c_[positions, np.ones(len(positions))] @ (perspective(FOV_DEG, width / height) @
                                                       look_at(eye, LOOK_AT, np.array([0.0, 1.0, 0.0]))).T
    in_front = clip[:, 3] > 0
    ndc = clip[:, :2] / clip[:, 3:4]
    pixel = np.c_[(ndc[:, 0] + 1) / 2 * width, (1 - ndc[:, 1]) / 2 * height]  # continuous, rows down
    covered = np.zeros((height, width), dtype=bool)
    for tri in triangles:
        if not in_front[tri].all():
            continue
        corners = pixel[tri]
        c0 = np.clip(np.floor(corners.min(axis=0) - 0.5).astype(int), 0, [width - 1, height - 1])
        c1 = np.clip(np.ceil(corners.max(axis=0) - 0.5).astype(int), 0, [width - 1, height - 1])
        rows, cols = np.mgrid[c0[1]:c1[1] + 1, c0[0]:c1[0] + 1]
        x, y = cols + 0.5, rows + 0.5  # pixel centres
        edge = [(corners[(k + 1) % 3, 0] - corners[k, 0]) * (y - corners[k, 1]) -
                (corners[(k + 1) % 3, 1] - corners[k, 1]) * (x - corners[k, 0]) for k in range(3)]
        inside = ((edge[0] >= 0) & (edge[1] >= 0) & (edge[2] >= 0)) | ((edge[0] <= 0) & (edge[1] <= 0) & (edge[2] <= 0))
        covered[rows[inside], cols[inside]] = True
    return covered


def main():
    if len(sys.argv) not in (6, 7):
        sys.exit(__doc__.splitlines()[0])
    mesh, mask_path = sys.argv[1], sys.argv[2]
    azimuth, polar, radius = (float(x) for x in sys.argv[3:6])
    positions, triangles = read_positions_and_triangles(mesh)
    mask = np.asarray(Image.open(mask_path).convert("L")) > 127
    own = silhouette(painter_frame(positions), triangles, azimuth, polar, radius, mask.shape[1], mask.shape[0])
    if len(sys.argv) == 7:
        Image.fromarray(own.astype(np.uint8) * 255).save(sys.argv[6])

    def iou(candidate):
        return (candidate & mask).sum() / max((candidate | mask).sum(), 1)

    fits = {"as is": iou(own), "upside down": iou(own[::-1]), "mirrored": iou(own[:, ::-1])}
    print(f"view ({azimuth:g}, {polar:g}, {radius:g}): IoU {fits['as is']:.4f} "
          f"(upside down {fits['upside down']:.4f}, mirrored {fits['mirrored']:.4f})")
    sys.exit(0 if fits["as is"] >= MIN_IOU and max(fits, key=fits.get) == "as is" else 1)


if __name__ == "__main__":
    main()
