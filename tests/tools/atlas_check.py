#!/usr/bin/python3
"""atlas_check.py MESH.obj [RES]: judges the UV atlas of an OBJ (`vt` + `f v/vt`), one JSON line.

The project's independent measure of an atlas (tests/atlas/unwrap_cli_test.cpp holds
`texture unwrap`'s own numbers against it), written from the definitions, not from the C++:
  faces            triangles (polygons split into fans)
  uv_faces         fraction of triangles with a texture index at every corner
  out_of_range     fraction of the UV coordinates those use that lie outside [0, 1] (1e-6 slack)
  charts           groups of triangles joined through UV edges (the same two texture indices)
  flipped          fraction of non-degenerate triangles whose UV winding is the minority of their
                   chart (a chart mirrored as a whole is fine)
  stretch_l2       Sander et al.'s L2 stretch of the map UV -> surface, UV area scaled to the
                   surface area first (1 = no stretch); stretch_max_p99: 99th percentile of
                   the larger singular value
  utilization      texel centres ((i + 0.5) / RES) strictly inside some triangle, over RES^2
  overlap          of those, the fraction inside two or more triangles
RES defaults to 1024.
"""
import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from mesh_text import read_obj  # noqa: E402

DEGENERATE = 1e-14


def chart_labels(uv_triangles):
    """Connected components of triangles through shared UV edges (min-label propagation)."""
    n = len(uv_triangles)
    edges = np.concatenate([uv_triangles[:, [0, 1]], uv_triangles[:, [1, 2]], uv_triangles[:, [2, 0]]])
    edges.sort(axis=1)
    owner = np.tile(np.arange(n), 3)
    _, edge_id = np.unique(edges, axis=0, return_inverse=True)
    edge_id = edge_id.reshape(-1)
    # Every triangle of an edge links to the edge's lowest-numbered triangle.
    first = np.full(edge_id.max() + 1, n, dtype=np.int64)
    np.minimum.at(first, edge_id, owner)
    a, b = owner, first[edge_id]
    label = np.arange(n)
    while True:
        low = np.minimum(label[a], label[b])
        new = label.copy()
        np.minimum.at(new, a, low)
        np.minimum.at(new, b, low)
        new = new[new]  # pointer jumping: follow labels to their own labels
        if np.array_equal(new, label):
            return label
        label = new


def singular_values(corners3, corners2):
    """Singular values of the Jacobian d(surface)/d(uv) of each triangle, largest first."""
    e3 = np.stack([corners3[:, 1] - corners3[:, 0], corners3[:, 2] - corners3[:, 0]], axis=2)  # [m, 3, 2]
    e2 = np.stack([corners2[:, 1] - corners2[:, 0], corners2[:, 2] - corners2[:, 0]], axis=2)  # [m, 2, 2]
    jacobian = e3 @ np.linalg.inv(e2)
    return np.linalg.svd(jacobian, compute_uv=False)


def texel_coverage(corners2, res):
    """How many triangles strictly contain each texel centre."""
    count = np.zeros((res, res), dtype=np.int32)
    grid = corners2 * res - 0.5  # texel centre (i + 0.5) / res sits at integer i here
    lo = np.clip(np.floor(grid.min(axis=1)).astype(np.int64), 0, res - 1)
    hi = np.clip(np.ceil(grid.max(axis=1)).astype(np.int64), 0, res - 1)
    for tri, (x0, y0), (x1, y1) in zip(grid, lo, hi):
        ys, xs = np.mgrid[y0:y1 + 1, x0:x1 + 1]
        side = []
        for k in range(3):
            a, b, sign = tri[k], tri[(k + 1) % 3], 1.0
            if tuple(a) > tuple(b):  # one rounding for an edge that two triangles share
                a, b, sign = b, a, -1.0
            side.append(sign * ((b[0] - a[0]) * (ys - a[1]) - (b[1] - a[1]) * (xs - a[0])))
        inside = ((side[0] > 0) & (side[1] > 0) & (side[2] > 0)) | ((side[0] < 0) & (side[1] < 0) & (side[2] < 0))
        count[ys[inside], xs[inside]] += 1
    return count


def check(path, res):
    positions, uvs, triangles, uv_triangles = read_obj(path)
    report = {"faces": int(len(triangles))}
    mapped = (uv_triangles >= 0).all(axis=1)
    report["uv_faces"] = float(mapped.mean()) if len(triangles) else 0.0
    if not mapped.any():
        return report
    triangles, uv_triangles = triangles[mapped], uv_triangles[mapped]
    used = uvs[np.unique(uv_triangles)]
    report["out_of_range"] = float(((used < -1e-6) | (used > 1 + 1e-6)).any(axis=1).mean())

    corners3, corners2 = positions[triangles], uvs[uv_triangles]
    area3 = 0.5 * np.linalg.norm(np.cross(corners3[:, 1] - corners3[:, 0], corners3[:, 2] - corners3[:, 0]), axis=1)
    d1, d2 = corners2[:, 1] - corners2[:, 0], corners2[:, 2] - corners2[:, 0]
    winding = 0.5 * (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
    proper = (area3 > DEGENERATE) & (np.abs(winding) > DEGENERATE)

    label = chart_labels(uv_triangles)
    charts, chart = np.unique(label, return_inverse=True)
    report["charts"] = int(len(charts))
    positive = np.bincount(chart[proper & (winding > 0)], minlength=len(charts))
    negative = np.bincount(chart[proper & (winding < 0)], minlength=len(charts))
    report["flipped"] = float(np.minimum(positive, negative).sum() / max(1, proper.sum()))

    scale = np.sqrt(area3.sum() / max(np.abs(winding).sum(), 1e-30))
    sigma = singular_values(corners3[proper], corners2[proper] * scale)
    weight = area3[proper]
    report["stretch_l2"] = float(np.sqrt((weight * (sigma ** 2).sum(axis=1) / 2).sum() / weight.sum()))
    report["stretch_max_p99"] = float(np.percentile(sigma[:, 0], 99))

    count = texel_coverage(corners2, res)
    covered = int((count > 0).sum())
    report["utilization"] = covered / float(res * res)
    report["overlap"] = float((count > 1).sum()) / max(covered, 1)
    return report


def main():
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__.splitlines()[0])
    print(json.dumps(check(sys.argv[1], int(sys.argv[2]) if len(sys.argv) == 3 else 1024)))


if __name__ == "__main__":
    main()
