"""The object's mesh to and from the OBJ files texture.cpp reads and writes.

Painting exports the evaluated mesh (modifiers applied) in world space, turned Y-up (texture.cpp's
frame: x, z, -y), as triangles with one `vt` per corner of the chosen UV map, so the atlas is
painted on the object's own UVs, texel for texel what Blender shows."""

import bpy

from .cli import SettingError


def _triangles(mesh):
    mesh.calc_loop_triangles()
    return mesh.loop_triangles


def _write_positions(out, mesh, matrix):
    for v in mesh.vertices:
        p = matrix @ v.co
        out.append("v %.9g %.9g %.9g\n" % (p.x, p.z, -p.y))


def export_painting_mesh(obj, depsgraph, path, uv_name):
    """Writes the evaluated mesh with UV map `uv_name` to `path`; returns the triangle count."""
    evaluated = obj.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    try:
        if uv_name not in mesh.uv_layers:
            raise SettingError("the modifiers of '%s' drop its UV map '%s'" % (obj.name, uv_name))
        uvs = mesh.uv_layers[uv_name].data
        out = ["# %s (texture.cpp Blender add-on: evaluated, world space, Y-up)\n" % obj.name]
        _write_positions(out, mesh, evaluated.matrix_world)
        for loop_uv in uvs:
            out.append("vt %.9g %.9g\n" % (loop_uv.uv[0], loop_uv.uv[1]))
        triangles = _triangles(mesh)
        for t in triangles:
            corners = ["%d/%d" % (t.vertices[k] + 1, t.loops[k] + 1) for k in range(3)]
            out.append("f %s\n" % " ".join(corners))
        if not len(triangles):
            raise SettingError("'%s' has no faces to paint" % obj.name)
        with open(path, "w", encoding="utf-8") as f:
            f.writelines(out)
        return len(triangles)
    finally:
        evaluated.to_mesh_clear()


def export_base_mesh(obj, path):
    """The object's own mesh (no modifiers, no UVs) as triangles, for `texture unwrap`."""
    mesh = obj.data
    out = ["# %s (texture.cpp Blender add-on: base mesh for unwrapping)\n" % obj.name]
    _write_positions(out, mesh, obj.matrix_world)
    triangles = _triangles(mesh)
    for t in triangles:
        out.append("f %d %d %d\n" % (t.vertices[0] + 1, t.vertices[1] + 1, t.vertices[2] + 1))
    with open(path, "w", encoding="utf-8") as f:
        f.writelines(out)
    return len(triangles)


def read_obj_uv_triangles(path):
    """The `vt` of every triangle of an OBJ that texture.cpp wrote, in file order."""
    uvs, faces = [], []
    with open(path, encoding="utf-8") as f:
        for line in f:
            if line.startswith("vt "):
                parts = line.split()
                uvs.append((float(parts[1]), float(parts[2])))
            elif line.startswith("f "):
                corners = line.split()[1:]
                faces.append([uvs[int(c.split("/")[1]) - 1] if "/" in c and c.split("/")[1] else None for c in corners])
    return faces


def add_unwrapped_uv_map(obj, unwrapped_obj, name):
    """Puts the atlas of `texture unwrap` (run on export_base_mesh's file) on the object as the
    UV map `name`. texture.cpp keeps the triangles in order, so triangle i is loop triangle i."""
    mesh = obj.data
    faces = read_obj_uv_triangles(unwrapped_obj)
    triangles = _triangles(mesh)
    if len(faces) != len(triangles) or any(len(f) != 3 or None in f for f in faces):
        raise SettingError("texture unwrap returned %d triangles for the %d of '%s'" %
                           (len(faces), len(triangles), obj.name))
    layer = mesh.uv_layers.new(name=name)
    if layer is None:
        raise SettingError("'%s' cannot take another UV map (Blender's limit is 8)" % obj.name)
    for t, face in zip(triangles, faces):
        for k in range(3):
            layer.data[t.loops[k]].uv = face[k]
    return layer.name
