"""Plain-text mesh reading for the project's checkers (OFF and OBJ; no other dependency than numpy).

Polygons are split into triangle fans. Indices come back 0-based; an OBJ face corner without a
texture index gets -1 there.
"""
import numpy as np


def _data_lines(path):
    with open(path, "r", errors="replace") as stream:
        for raw in stream:
            line = raw.split("#", 1)[0].strip()
            if line:
                yield line


def _fan(corners):
    return [(corners[0], corners[i], corners[i + 1]) for i in range(1, len(corners) - 1)]


def read_off(path):
    """Returns (positions [n, 3], triangles [m, 3])."""
    tokens = " ".join(_data_lines(path)).split()
    if not tokens or not tokens[0].endswith("OFF"):
        raise ValueError(f"{path}: not an OFF file")
    n_vertices, n_faces = int(tokens[1]), int(tokens[2])
    at = 4  # after the header and its edge count
    positions = np.array(tokens[at:at + 3 * n_vertices], dtype=np.float64).reshape(n_vertices, 3)
    at += 3 * n_vertices
    triangles = []
    for _ in range(n_faces):
        count = int(tokens[at])
        triangles += _fan([int(t) for t in tokens[at + 1:at + 1 + count]])
        at += 1 + count
    return positions, np.array(triangles, dtype=np.int64).reshape(-1, 3)


def read_obj(path):
    """Returns (positions [n, 3], uvs [k, 2], triangles [m, 3], uv_triangles [m, 3])."""
    positions, uvs, corners_v, corners_t = [], [], [], []

    def resolve(text, count):
        index = int(text)
        return index - 1 if index > 0 else count + index

    for line in _data_lines(path):
        head, *rest = line.split()
        if head == "v":
            positions.append([float(x) for x in rest[:3]])
        elif head == "vt":
            uvs.append([float(x) for x in rest[:2]])
        elif head == "f":
            vs, ts = [], []
            for corner in rest:
                fields = corner.split("/")
                vs.append(resolve(fields[0], len(positions)))
                ts.append(resolve(fields[1], len(uvs)) if len(fields) > 1 and fields[1] else -1)
            corners_v += _fan(vs)
            corners_t += _fan(ts)
    return (np.array(positions, dtype=np.float64).reshape(-1, 3), np.array(uvs, dtype=np.float64).reshape(-1, 2),
            np.array(corners_v, dtype=np.int64).reshape(-1, 3), np.array(corners_t, dtype=np.int64).reshape(-1, 3))


def read_positions_and_triangles(path):
    if str(path).lower().endswith(".off"):
        return read_off(path)
    positions, _, triangles, _ = read_obj(path)
    return positions, triangles
