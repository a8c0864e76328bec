"""The painted texture on the object: Image Texture (on the run's UV map) -> Principled BSDF."""

import bpy

MATERIAL_TAG = "texture_cpp"


def _new_node(nodes, kind, location):
    node = nodes.new(kind)
    node.location = location
    return node


def apply_texture(obj, texture_png, uv_name):
    """A material "texture.cpp OBJECT" with the image of `texture_png` (packed into the .blend,
    so painting on it and saving never touches the run folder) in every material slot."""
    image = bpy.data.images.load(texture_png, check_existing=False)
    image.name = "texture.cpp %s" % obj.name
    image.pack()
    name = "texture.cpp %s" % obj.name
    material = bpy.data.materials.get(name)
    if material is None or not material.get(MATERIAL_TAG):
        material = bpy.data.materials.new(name)
        material[MATERIAL_TAG] = True
    if hasattr(material, "use_nodes") and not material.use_nodes:
        material.use_nodes = True  # always on (and deprecated) from Blender 5.0
    nodes = material.node_tree.nodes
    links = material.node_tree.links
    old_images = [n.image for n in nodes if n.bl_idname == "ShaderNodeTexImage" and n.image]
    nodes.clear()
    output = _new_node(nodes, "ShaderNodeOutputMaterial", (300, 0))
    bsdf = _new_node(nodes, "ShaderNodeBsdfPrincipled", (0, 0))
    texture = _new_node(nodes, "ShaderNodeTexImage", (-350, 0))
    uv_map = _new_node(nodes, "ShaderNodeUVMap", (-600, 0))
    texture.image = image
    texture.interpolation = "Linear"
    texture.extension = "EXTEND"  # texture.cpp clamps at the atlas border too
    uv_map.uv_map = uv_name
    links.new(uv_map.outputs["UV"], texture.inputs["Vector"])
    links.new(texture.outputs["Color"], bsdf.inputs["Base Color"])
    links.new(bsdf.outputs["BSDF"], output.inputs["Surface"])
    if not obj.material_slots:
        obj.data.materials.append(material)
    for slot in obj.material_slots:
        slot.material = material
    for old in old_images:  # the previous run's image, when nothing else uses it
        if old.users == 0:
            bpy.data.images.remove(old)
    return material


def texture_node(obj):
    """The Image Texture node of the object's texture.cpp material, or None."""
    for slot in obj.material_slots:
        material = slot.material
        if material is None or not material.get(MATERIAL_TAG) or not material.node_tree:
            continue
        for node in material.node_tree.nodes:
            if node.bl_idname == "ShaderNodeTexImage" and node.image:
                return node
    return None


def any_image_texture(obj):
    """The first image of the object's materials (a textured object to learn a concept from)."""
    node = texture_node(obj)
    if node:
        return node.image
    for slot in obj.material_slots:
        if slot.material and slot.material.node_tree:
            for node in slot.material.node_tree.nodes:
                if node.bl_idname == "ShaderNodeTexImage" and node.image:
                    return node.image
    return None


def save_image_copy(image, path):
    """Writes the image's current pixels (with what was painted on it) as a PNG at `path`,
    without changing the image's own file or packed data."""
    copy = bpy.data.images.new("texture.cpp scribble", image.size[0], image.size[1], alpha=False)
    try:
        copy.pixels.foreach_set(_pixels(image))
        copy.filepath_raw = path
        copy.file_format = "PNG"
        copy.save()
    finally:
        bpy.data.images.remove(copy)


def _pixels(image):
    values = [0.0] * (image.size[0] * image.size[1] * image.channels)
    image.pixels.foreach_get(values)
    if image.channels == 4:
        return values
    out = []
    for i in range(0, len(values), image.channels):
        px = values[i:i + image.channels]
        out += (px + [px[-1]] * 3)[:3] + [1.0]
    return out
