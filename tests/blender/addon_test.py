"""The Blender add-on (blender/texture_cpp/, issue 25) in a real headless Blender:
    blender -b --factory-startup --python-exit-code 1 -P addon_test.py -- --texture T --zip Z --work W
    python3 addon_test.py -- ...   (PyPI's bpy module)
Installs the zip, enables it, imports CGAL's cow with a UV map and paints it with tiny
random-weight models; checks the material's pixels, the UV map, a Cycles render against
`texture render`, a scribble edit, Cancel + Resume, an object without UVs, and one-line errors.
Run by ctest through run_blender_test.sh (label `blender`)."""

import math
import json
import os
import shutil
import struct
import subprocess
import sys
import tarfile
import time
import zlib

import bpy

ARGS = dict(zip(sys.argv[sys.argv.index("--") + 1::2], sys.argv[sys.argv.index("--") + 2::2]))
TEXTURE = ARGS["--texture"]
WORK = ARGS["--work"]
ATLAS = 256
RENDER = 384  # the edit masks reach 37 px: at 384 px that is a small part of the cow
VIEWS = [(0, 60, 1.5), (180, 60, 1.5)]
CHECK_VIEW = (30, 75, 1.6)  # the render comparison's camera: none of the painted views


def log(*a):
    print("addon_test:", *a, flush=True)


def check(condition, message):
    if not condition:
        raise AssertionError(message)


def run(*argv):
    r = subprocess.run([str(a) for a in argv], capture_output=True, text=True)
    check(r.returncode == 0, "%s failed (%d): %s" % (" ".join(map(str, argv)), r.returncode, r.stderr))
    return r.stdout


# ---- PNG, independent of Blender's image loader -------------------------------------------------
def read_png(path):
    """8-bit RGB / RGBA / grey PNG -> (width, height, channels, rows of bytes), row 0 on top."""
    with open(path, "rb") as f:
        data = f.read()
    check(data[:8] == b"\x89PNG\r\n\x1a\n", path + ": not a PNG")
    pos, idat = 8, b""
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, colour, _, _, interlace = struct.unpack(">IIBBBBB", body)
            check(depth == 8 and interlace == 0 and colour in (0, 2, 6), path + ": unsupported PNG")
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    ch = {0: 1, 2: 3, 6: 4}[colour]
    raw = zlib.decompress(idat)
    stride = w * ch
    rows, prev = [], bytearray(stride)
    for y in range(h):
        ft = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - ch] if i >= ch else 0
            b = prev[i]
            c = prev[i - ch] if i >= ch else 0
            if ft == 1:
                line[i] = (line[i] + a) & 255
            elif ft == 2:
                line[i] = (line[i] + b) & 255
            elif ft == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif ft == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(bytes(line))
        prev = line
    return w, h, ch, rows


def image_bytes(image):
    """Blender image pixels as RGB bytes, rows top first (Blender's first row is the bottom)."""
    w, h = image.size
    values = [0.0] * (w * h * image.channels)
    image.pixels.foreach_get(values)
    c = image.channels
    rows = []
    for y in range(h - 1, -1, -1):
        row = bytearray()
        for x in range(w):
            i = (y * w + x) * c
            row += bytes(int(round(values[i + k] * 255)) for k in range(3))
        rows.append(bytes(row))
    return rows


def set_image_bytes(image, rows):
    w, h = image.size
    values = []
    for y in range(h - 1, -1, -1):
        for x in range(w):
            values += [rows[y][3 * x] / 255, rows[y][3 * x + 1] / 255, rows[y][3 * x + 2] / 255, 1.0]
    image.pixels.foreach_set(values)
    image.update()


def rgb_rows(path):
    w, h, ch, rows = read_png(path)
    return [bytes(b for x in range(w) for b in row[x * ch:x * ch + 3]) for row in rows]


# ---- texture.cpp's frame and cameras (geometry/mesh.cpp normalize_mesh, render/camera.cpp) ------
def read_obj(path):
    v, vt, faces = [], [], []
    with open(path) as f:
        for line in f:
            p = line.split()
            if not p:
                continue
            if p[0] == "v":
                v.append(tuple(float(x) for x in p[1:4]))
            elif p[0] == "vt":
                vt.append((float(p[1]), float(p[2])))
            elif p[0] == "f":
                faces.append([tuple(int(i) - 1 for i in c.split("/")[:2]) for c in p[1:4]])
    return v, vt, faces


def normalization(positions):
    unique = sorted(set(positions))  # the reader welds equal positions
    c = [sum(p[k] for p in unique) / len(unique) for k in range(3)]
    r = max(math.sqrt(sum((p[k] - c[k]) ** 2 for k in range(3))) for p in unique)
    return c, 0.6 / r


def to_normalized(p, norm):
    c, s = norm
    return ((p[0] - c[0]) * s, (p[1] - c[1]) * s + 0.25, (p[2] - c[2]) * s)


def from_normalized(q, norm):
    c, s = norm
    return (q[0] / s + c[0], (q[1] - 0.25) / s + c[1], q[2] / s + c[2])


def eye_of(view):
    a, p, r = math.radians(view[0]), math.radians(view[1]), view[2]
    return (r * math.sin(p) * math.sin(a), r * math.cos(p), r * math.sin(p) * math.cos(a))


def sub(a, b):
    return tuple(x - y for x, y in zip(a, b))


def dot(a, b):
    return sum(x * y for x, y in zip(a, b))


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def unit(a):
    n = math.sqrt(dot(a, a))
    return tuple(x / n for x in a)


def project(q, view, size):
    """Pixel (x, y) of normalised point q in the orbit camera (look at (0, 0.25, 0), up +Y, fov 60)."""
    eye = eye_of(view)
    forward = unit(sub((0, 0.25, 0), eye))
    right = unit(cross(forward, (0, 1, 0)))
    up = cross(right, forward)
    d = sub(q, eye)
    z = dot(d, forward)
    t = math.tan(math.radians(30))
    return ((dot(d, right) / (z * t) + 1) * size / 2, (1 - dot(d, up) / (z * t)) * size / 2)


def blender_point(p):
    """texture.cpp's Y-up export frame (x, z, -y of Blender) back to Blender's world."""
    return (p[0], -p[2], p[1])


def texel_points(obj_path, size):
    """texel (col, row) -> (normalised 3D point, normal) for the texels the UV triangles cover."""
    v, vt, faces = read_obj(obj_path)
    norm = normalization(v)
    q = [to_normalized(p, norm) for p in v]
    out = {}
    for f in faces:
        P = [q[c[0]] for c in f]
        T = [(vt[c[1]][0] * size, (1 - vt[c[1]][1]) * size) for c in f]
        n = unit(cross(sub(P[1], P[0]), sub(P[2], P[0]))) if cross(sub(P[1], P[0]), sub(P[2], P[0])) != (0, 0, 0) \
            else (0, 0, 0)
        x0, x1 = int(min(t[0] for t in T)), int(max(t[0] for t in T)) + 1
        y0, y1 = int(min(t[1] for t in T)), int(max(t[1] for t in T)) + 1
        den = (T[1][1] - T[2][1]) * (T[0][0] - T[2][0]) + (T[2][0] - T[1][0]) * (T[0][1] - T[2][1])
        if abs(den) < 1e-12:
            continue
        for y in range(max(0, y0), min(size, y1 + 1)):
            for x in range(max(0, x0), min(size, x1 + 1)):
                px, py = x + 0.5, y + 0.5
                a = ((T[1][1] - T[2][1]) * (px - T[2][0]) + (T[2][0] - T[1][0]) * (py - T[2][1])) / den
                b = ((T[2][1] - T[0][1]) * (px - T[2][0]) + (T[0][0] - T[2][0]) * (py - T[2][1])) / den
                c = 1 - a - b
                if min(a, b, c) >= -1e-6:
                    out[(x, y)] = (tuple(a * P[0][k] + b * P[1][k] + c * P[2][k] for k in range(3)), n)
    return out, norm


# ---- scene --------------------------------------------------------------------------------------
def reset_scene():
    for o in list(bpy.data.objects):
        bpy.data.objects.remove(o, do_unlink=True)


def import_obj(path):
    before = set(bpy.data.objects)
    bpy.ops.wm.obj_import(filepath=path)
    new = [o for o in bpy.data.objects if o not in before]
    check(len(new) == 1, "importing %s made %d objects" % (path, len(new)))
    obj = new[0]
    bpy.context.view_layer.objects.active = obj
    obj.select_set(True)
    return obj


def uv_values(obj, name):
    layer = obj.data.uv_layers[name]
    values = [0.0] * (2 * len(layer.data))
    layer.data.foreach_get("uv", values)
    return values


def expect_one_line_error(call, *words):
    try:
        call()
    except RuntimeError as e:
        text = str(e).strip()
        if text.startswith("Error: "):  # how bpy.ops raises an operator's error report
            text = text[len("Error: "):]
        check("\n" not in text, "not one line: %r" % text)
        check("Traceback" not in text, "a traceback reached the user: %r" % text)
        for w in words:
            check(w in text, "%r does not say %r" % (text, w))
        return text
    raise AssertionError("expected an error report")


def install_addon():
    bpy.ops.preferences.addon_install(filepath=ARGS["--zip"], overwrite=True)
    bpy.ops.preferences.addon_enable(module="texture_cpp")
    check(hasattr(bpy.types, "VIEW3D_PT_texture_cpp"), "the panel is not registered")
    prefs = bpy.context.preferences.addons["texture_cpp"].preferences
    installed = sys.modules["texture_cpp"]
    check(os.path.realpath(installed.cli.find_binary("")) == os.path.realpath(TEXTURE),
          "the installed add-on does not find the build's binary by itself")
    return prefs


def cycles_render(obj, image_node, view, norm, path):
    """Cycles CPU, emission from the add-on's Image Texture node, Standard view: texel values out."""
    scene = bpy.context.scene
    tree = image_node.id_data  # the material's node tree
    nodes, links = tree.nodes, tree.links
    emission = nodes.get("test emission") or nodes.new("ShaderNodeEmission")
    emission.name = "test emission"
    output = [n for n in nodes if n.bl_idname == "ShaderNodeOutputMaterial"][0]
    links.new(image_node.outputs["Color"], emission.inputs["Color"])
    links.new(emission.outputs["Emission"], output.inputs["Surface"])
    camera_data = bpy.data.cameras.new("test camera")
    camera_data.sensor_fit = "VERTICAL"
    camera_data.angle = math.radians(60)
    camera_data.clip_start = 0.001 / norm[1]
    camera_data.clip_end = 100 / norm[1]
    camera = bpy.data.objects.new("test camera", camera_data)
    scene.collection.objects.link(camera)
    eye = blender_point(from_normalized(eye_of(view), norm))
    target = blender_point(from_normalized((0, 0.25, 0), norm))
    camera.location = eye
    from mathutils import Vector
    camera.rotation_euler = (Vector(target) - Vector(eye)).to_track_quat("-Z", "Y").to_euler()
    scene.camera = camera
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = 1
    scene.cycles.use_denoising = False
    scene.cycles.pixel_filter_type = "BOX"
    scene.cycles.filter_width = 0.01  # one ray through each pixel's centre, as the rasteriser
    scene.render.resolution_x = scene.render.resolution_y = RENDER
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = True
    scene.render.dither_intensity = 0.0
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_mode = "RGBA"
    scene.render.image_settings.color_depth = "8"
    scene.render.filepath = path
    bpy.ops.render.render(write_still=True)
    bpy.data.objects.remove(camera, do_unlink=True)
    return path


def compare_renders(blender_png, color_png, mask_png):
    w, h, ch, b_rows = read_png(blender_png)
    _, _, cch, c_rows = read_png(color_png)
    _, _, mch, m_rows = read_png(mask_png)
    inter = union = 0
    se, n = 0.0, 0
    for y in range(h):
        for x in range(w):
            in_blender = b_rows[y][x * ch + 3] >= 128
            in_texture = m_rows[y][x * mch] >= 128
            inter += in_blender and in_texture
            union += in_blender or in_texture
            if in_blender and in_texture:
                for k in range(3):
                    d = b_rows[y][x * ch + k] - c_rows[y][x * cch + k]
                    se += d * d
                n += 3
    iou = inter / max(union, 1)
    mse = se / max(n, 1)
    psnr = 99.0 if mse == 0 else 10 * math.log10(255.0 ** 2 / mse)
    return iou, psnr


# ---- the tests ----------------------------------------------------------------------------------
def main():
    t0 = time.time()
    log("Blender", bpy.app.version_string)
    os.makedirs(WORK, exist_ok=True)
    if bpy.app.version >= (2, 80, 0) and not bpy.app.binary_path:  # the bpy module
        bpy.ops.wm.read_factory_settings(use_empty=True)
    reset_scene()
    prefs = install_addon()
    settings = bpy.context.scene.texture_cpp

    # Data: CGAL's cow with a UV map from `texture unwrap`, tiny models, a small config.
    tarball = "/usr/share/doc/libcgal-dev/data.tar.gz"
    if not os.path.isfile(tarball):
        if os.environ.get("CI") == "true":
            raise AssertionError("libcgal-demo data is missing, and CI=true requires it")
        print("SKIP: libcgal-demo data is missing (scripts/install-deps.sh installs it)")
        sys.exit(77)
    with tarfile.open(tarball) as tar:
        member = tar.getmember("data/meshes/cow.off")
        with open(os.path.join(WORK, "cow.off"), "wb") as out:
            out.write(tar.extractfile(member).read())
    cow_uv = os.path.join(WORK, "cow_uv.obj")
    run(TEXTURE, "unwrap", os.path.join(WORK, "cow.off"), "-o", cow_uv, "--resolution", ATLAS)
    models = os.path.join(WORK, "models")
    run(TEXTURE, "make-tiny-model", "--kind", "depth", os.path.join(models, "depth"))
    run(TEXTURE, "make-tiny-model", "--kind", "inpaint", "--seed", "1", os.path.join(models, "inpaint"))
    config = os.path.join(WORK, "fast.json")
    with open(config, "w") as f:
        f.write('{"camera": {"render_size": %d, "views": %s}, "crop": {"image_size": 64},'
                ' "guide": {"num_inference_steps": 3, "dtype": "fp32"}}\n' % (RENDER, [list(v) for v in VIEWS]))
    prefs.output_dir = os.path.join(WORK, "runs")
    settings.config_file = config
    settings.atlas_size = str(ATLAS)
    cow = import_obj(cow_uv)
    uv_name = cow.data.uv_layers.active.name
    uvs_before = uv_values(cow, uv_name)

    # Settings the user gets wrong: one line each, naming what to fix.
    prefs.binary = os.path.join(WORK, "no-such-dir", "texture")
    expect_one_line_error(lambda: bpy.ops.texture_cpp.paint(prompt="a cow"), "Binary", "Preferences")
    prefs.binary = ""
    prefs.depth_model = os.path.join(WORK, "no-such-model")
    expect_one_line_error(lambda: bpy.ops.texture_cpp.paint(prompt="a cow"), "Depth model")
    prefs.depth_model = os.path.join(models, "depth")
    prefs.inpaint_model = os.path.join(models, "inpaint")
    settings.config_file = os.path.join(WORK, "missing.json")
    text = expect_one_line_error(lambda: bpy.ops.texture_cpp.paint(prompt="a cow"), "missing.json")
    check(text.startswith("texture.cpp: error:"), "the CLI's own error is not the report: %r" % text)
    settings.config_file = config
    check("texture_cpp_run" not in cow and not any(m.get("texture_cpp") for m in bpy.data.materials),
          "a failed run left a run or a material")
    log("errors ok, %.0f s" % (time.time() - t0))

    # Paint: the material's image is RUN/texture.png, on the object's own, unchanged UV map.
    result = bpy.ops.texture_cpp.paint(prompt="a spotted cow", seed=7)
    check(result == {"FINISHED"}, "paint returned %s" % result)
    run_dir = cow["texture_cpp_run"]
    texture_png = os.path.join(run_dir, "texture.png")
    check(os.path.isfile(texture_png), "no texture.png in " + run_dir)
    node = sys.modules["texture_cpp"].material.texture_node(cow)
    check(node is not None, "no texture.cpp material with an Image Texture")
    check(tuple(node.image.size) == (ATLAS, ATLAS), "image size %s" % (tuple(node.image.size),))
    check(image_bytes(node.image) == rgb_rows(texture_png), "the material's pixels differ from RUN/texture.png")
    uv_nodes = [n for n in node.id_data.nodes if n.bl_idname == "ShaderNodeUVMap"]
    check(len(uv_nodes) == 1 and uv_nodes[0].uv_map == uv_name, "the texture is not on the UV map " + uv_name)
    check(node.inputs["Vector"].links[0].from_node == uv_nodes[0], "the UV Map node does not feed the texture")
    bsdf = node.outputs["Color"].links[0].to_node
    check(bsdf.bl_idname == "ShaderNodeBsdfPrincipled", "the texture does not feed a Principled BSDF")
    check(uv_values(cow, uv_name) == uvs_before, "the UV map changed")
    check(len(cow.data.uv_layers) == 1, "a UV map was added to a mesh that has one")
    log("paint ok, %.0f s" % (time.time() - t0))

    # Cycles matches `texture render` of the same view; the V-flipped texture does not.
    points, norm = texel_points(os.path.join(run_dir, "input.obj"), ATLAS)
    view = ",".join(str(x) for x in CHECK_VIEW)
    color = os.path.join(WORK, "texture_render.png")
    mask = os.path.join(WORK, "texture_mask.png")
    mesh_in = os.path.join(run_dir, "input.obj")
    run(TEXTURE, "render", mesh_in, "--texture", texture_png, "--view", view, "--size", RENDER, "-o", color)
    run(TEXTURE, "render", mesh_in, "--view", view, "--size", RENDER, "--what", "mask", "-o", mask)
    iou, psnr = compare_renders(cycles_render(cow, node, CHECK_VIEW, norm, os.path.join(WORK, "cycles.png")), color,
                                mask)
    log("Cycles vs texture render: IoU %.4f, PSNR %.2f dB" % (iou, psnr))
    check(iou >= 0.98 and psnr >= 28, "Cycles render differs: IoU %.4f, PSNR %.2f dB" % (iou, psnr))
    rows = image_bytes(node.image)
    set_image_bytes(node.image, rows[::-1])
    iou_f, psnr_f = compare_renders(cycles_render(cow, node, CHECK_VIEW, norm, os.path.join(WORK, "flipped.png")),
                                    color, mask)
    log("V-flipped: IoU %.4f, PSNR %.2f dB" % (iou_f, psnr_f))
    check(psnr_f < 28, "a V-flipped texture passes the render check (PSNR %.2f dB)" % psnr_f)
    set_image_bytes(node.image, rows)
    log("render ok, %.0f s" % (time.time() - t0))

    # Scribble edit: a red patch on the front of the cow, drawn on the image; the edit changes
    # only texels whose front-view pixel lies within the masks' reach of the patch.
    eye = eye_of(VIEWS[0])
    front = [(t, p) for t, (p, n) in points.items() if dot(n, sub(eye, p)) > 0.5 * math.sqrt(dot(sub(eye, p),
                                                                                                   sub(eye, p)))]
    centre = min(front, key=lambda tp: (project(tp[1], VIEWS[0], RENDER)[0] - RENDER / 2) ** 2 +
                 (project(tp[1], VIEWS[0], RENDER)[1] - RENDER * 0.55) ** 2)[1]
    patch = [t for t, p in front if math.dist(p, centre) < 0.05]
    check(len(patch) >= 8, "scribble patch of %d texels" % len(patch))
    scribbled = [bytearray(r) for r in rows]
    for (x, y) in patch:
        scribbled[y][3 * x:3 * x + 3] = bytes((230, 20, 20))
    set_image_bytes(node.image, [bytes(r) for r in scribbled])
    settings.edit_prompt = "a cow with a red spot"
    result = bpy.ops.texture_cpp.edit(scribbles=True)
    check(result == {"FINISHED"}, "edit returned %s" % result)
    edit_dir = cow["texture_cpp_run"]
    check(edit_dir != run_dir, "the edit did not become the object's run")
    after = rgb_rows(os.path.join(edit_dir, "texture.png"))
    check(image_bytes(sys.modules["texture_cpp"].material.texture_node(cow).image) == after,
          "the material does not show the edit")
    patch_px = [project(points[t][0], VIEWS[0], RENDER) for t in patch]
    reach = (31 + 25 + 21) / 2 + 3  # (edit_dilation + mask_dilation + blur_kernel) / 2, +3 px of resampling
    changed = far = 0
    worst = 0.0
    for t, (p, n) in points.items():
        x, y = t
        l1 = sum(abs(after[y][3 * x + k] - rows[y][3 * x + k]) for k in range(3))
        if l1 <= 0.1 * 255 or t in patch:
            continue
        changed += 1
        px = project(p, VIEWS[0], RENDER)
        d = min(math.dist(px, q) for q in patch_px)
        worst = max(worst, d)
        far += d > reach
    log("edit: %d texels changed besides the %d scribbled, farthest %.1f px from it (reach %.1f)" %
        (changed, len(patch), worst, reach))
    check(changed > 0, "the edit changed nothing around the scribble")
    check(far == 0, "%d texels far from the scribble changed (farthest %.1f px)" % (far, worst))
    repainted = sum(after[y][3 * x:3 * x + 3] != bytes((230, 20, 20)) for (x, y) in patch)
    check(repainted >= len(patch) // 2, "only %d of %d scribbled texels were repainted" % (repainted, len(patch)))
    log("edit ok, %.0f s" % (time.time() - t0))

    # Cancel + Resume: a run stopped after its first view (as Esc / Cancel does) continues.
    cli = sys.modules["texture_cpp"].cli
    ops = sys.modules["texture_cpp"].operators
    resumable = os.path.join(WORK, "runs", "resumable")
    os.makedirs(resumable)
    shutil.copy(os.path.join(run_dir, "input.obj"), os.path.join(resumable, "input.obj"))
    job = cli.Job([TEXTURE, "paint", os.path.join(resumable, "input.obj"), "-o", resumable, "--prompt", "a cow",
                   "--progress", "json", "--texture-size", str(ATLAS), "--config", config] +
                  cli.model_arguments(prefs.depth_model, prefs.inpaint_model), "paint", resumable)
    # Interrupted during view 1's diffusion, the run finishes view 1 and stops before view 2.
    while job.poll() is None and (job.last_event or {}).get("event") != "step":
        time.sleep(0.02)
    job.interrupt()
    check(job.wait() == 0 and job.stopped(), "the interrupted run did not stop cleanly: %s" % job.lines[-3:])
    check(ops.run_is_resumable(resumable), "the stopped run is not resumable")
    cow["texture_cpp_run"] = resumable
    result = bpy.ops.texture_cpp.resume()
    check(result == {"FINISHED"}, "resume returned %s" % result)
    check(image_bytes(ops.material.texture_node(cow).image) == rgb_rows(os.path.join(resumable, "texture.png")),
          "the resumed texture is not on the object")
    log("cancel + resume ok, %.0f s" % (time.time() - t0))

    # An object without UVs (and a modifier): it gets the map "texture.cpp" from the atlas.
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=2)
    ball = bpy.context.active_object
    while ball.data.uv_layers:
        ball.data.uv_layers.remove(ball.data.uv_layers[0])
    ball.modifiers.new("subdivide", "SUBSURF").levels = 1
    bpy.context.scene.texture_cpp.fast = True  # ... painted with `texture paint --fast`
    result = bpy.ops.texture_cpp.paint(prompt="a ball", seed=1)
    check(result == {"FINISHED"}, "paint without UVs returned %s" % result)
    with open(os.path.join(ball["texture_cpp_run"], "run.json")) as f:
        recorded = json.load(f)
    check("--fast" in recorded["command_line"], "Fast did not run --fast: %s" % recorded["command_line"])
    check(recorded["config"]["diffusion"]["cache_interval"] == 3 and
          recorded["config"]["guide"]["num_inference_steps"] == 15, "Fast is not the --fast preset")
    check([l.name for l in ball.data.uv_layers] == ["texture.cpp"], "UV maps %s" % list(ball.data.uv_layers.keys()))
    uv_node = [n for n in ops.material.texture_node(ball).id_data.nodes if n.bl_idname == "ShaderNodeUVMap"]
    check(uv_node[0].uv_map == "texture.cpp", "the texture is not on the new UV map")
    check(len(set(uv_values(ball, "texture.cpp"))) > 8, "the new UV map is empty")
    log("no-UV object ok, %.0f s" % (time.time() - t0))
    log("all passed in %.0f s" % (time.time() - t0))


main()
