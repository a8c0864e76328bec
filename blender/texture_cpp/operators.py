"""Paint / Resume / Edit / Learn / Cancel. Each starts one `texture` child process (cli.Job);
with a window, a modal timer follows its `--progress json` lines (panel, status bar, latest view
image) and Esc or Cancel stops it (resumable); in background mode (`blender -b`) the operator
waits for it, so scripts can drive it. Errors are one-line reports, never tracebacks."""

import json
import os
import re
import shutil
import subprocess
import tempfile
import time

import bpy

from . import cli, material, mesh_io
from .cli import SettingError

UNWRAPPED_UV_NAME = "texture.cpp"
RUN_KEY = "texture_cpp_run"  # obj[RUN_KEY]: the run folder of the object's texture
UV_KEY = "texture_cpp_uv"  # obj[UV_KEY]: the UV map the texture belongs to


class ActiveJob:
    job = None
    object_name = ""
    on_done = None
    preview_key = None


_active = ActiveJob()
_previews = None


def active_job():
    return _active.job


def preferences(context):
    return context.preferences.addons[__package__].preferences


def _settings(context):
    return context.scene.texture_cpp


def runs_folder(context):
    folder = preferences(context).output_dir
    if folder:
        return os.path.abspath(bpy.path.abspath(folder))
    if bpy.data.filepath:
        return os.path.join(os.path.dirname(bpy.data.filepath), "texture_cpp_runs")
    return os.path.join(tempfile.gettempdir(), "texture_cpp_runs")


def new_run_dir(context, obj, kind):
    base = runs_folder(context)
    stem = "%s-%s-%s" % (re.sub(r"[^A-Za-z0-9_.-]+", "_", obj.name), kind, time.strftime("%Y%m%d-%H%M%S"))
    path, n = os.path.join(base, stem), 1
    while os.path.exists(path):
        n += 1
        path = os.path.join(base, "%s-%d" % (stem, n))
    try:
        os.makedirs(path)
    except OSError as e:
        raise SettingError("cannot make the run folder %s (%s): fix 'Output folder' in %s" %
                           (path, e.strerror, cli.SETTINGS_HINT))
    return path


def mesh_object(context):
    obj = context.active_object
    if obj is None or obj.type != "MESH":
        raise SettingError("select a mesh object to paint")
    return obj


def object_run(obj):
    run = obj.get(RUN_KEY, "")
    if not run or not os.path.isdir(run):
        raise SettingError("'%s' has no texture.cpp run folder (paint it first)" % obj.name)
    return run


def run_is_resumable(run):
    return bool(run) and os.path.isfile(os.path.join(run, "run.json")) and not os.path.isfile(
        os.path.join(run, "texture.png"))


def _redraw(context):
    screen = getattr(context, "screen", None)
    if screen is None:
        return
    for area in screen.areas:
        if area.type == "VIEW_3D":
            area.tag_redraw()


def latest_preview_icon():
    """The icon id of the latest view image of the active job (0 when none)."""
    job = _active.job
    if job is None or not job.latest_image or _previews is None:
        return 0
    key = job.latest_image
    if key not in _previews:
        if not os.path.isfile(key):
            return 0
        _previews.load(key, key, "IMAGE")
    return _previews[key].icon_id


class JobOperator:
    """Starts a cli.Job and follows it: modal with a window, synchronous in background mode."""

    _timer = None

    def execute(self, context):
        if _busy(self):
            return {"CANCELLED"}
        return _guard(self, lambda: self._start(context))

    def start(self, context, job, obj, on_done):
        _active.job, _active.object_name, _active.on_done = job, obj.name, on_done
        if bpy.app.background or context.window is None:
            def print_progress(j):
                if j.last_event is not None and j.last_event is not getattr(j, "_printed", None):
                    j._printed = j.last_event
                    print(j.status_text(), flush=True)
            code = job.wait(print_progress)
            return self.finish(context, code)
        wm = context.window_manager
        self._timer = wm.event_timer_add(0.25, window=context.window)
        wm.modal_handler_add(self)
        context.workspace.status_text_set(job.status_text())
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        job = _active.job
        if job is None:
            return self._end_modal(context, {"CANCELLED"})
        if event.type == "ESC" and event.value == "PRESS":
            job.interrupt()
            return {"RUNNING_MODAL"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        code = job.poll()
        context.workspace.status_text_set(job.status_text())
        _redraw(context)
        if code is None:
            return {"PASS_THROUGH"}
        return self._end_modal(context, self.finish(context, code))

    def _end_modal(self, context, result):
        if self._timer is not None:
            context.window_manager.event_timer_remove(self._timer)
            self._timer = None
        context.workspace.status_text_set(None)
        _redraw(context)
        return result

    def finish(self, context, code):
        job, on_done = _active.job, _active.on_done
        obj = bpy.data.objects.get(_active.object_name)
        _active.job = None
        _active.on_done = None
        if obj is None:
            self.report({"ERROR"}, "texture.cpp: the object was deleted while it was painted")
            return {"CANCELLED"}
        if code == 0 and not job.stopped():
            try:
                message = on_done(context, obj, job)
            except (SettingError, OSError, RuntimeError) as e:
                self.report({"ERROR"}, "texture.cpp: %s" % e)
                return {"CANCELLED"}
            self.report({"INFO"}, message)
            return {"FINISHED"}
        if job.stopped() and job.kind in ("paint", "resume", "edit"):
            event = job.last_event or {}
            if job.kind == "edit":
                obj[RUN_KEY] = job.run_dir
            self.report({"WARNING"}, "texture.cpp: stopped after view %s of %s; Resume continues %s" %
                        (event.get("views_done", "?"), event.get("views", "?"), job.run_dir))
            return {"CANCELLED"}
        if code == 3 and job.kind == "edit":
            shutil.rmtree(job.run_dir, ignore_errors=True)  # nothing was edited: no run to keep
            self.report({"INFO"}, "texture.cpp: %s" % (job.lines[-1] if job.lines else "nothing to edit"))
            return {"CANCELLED"}
        if job.kind in ("paint", "edit") and not os.path.isfile(os.path.join(job.run_dir, "run.json")):
            shutil.rmtree(job.run_dir, ignore_errors=True)  # the CLI refused before starting a run
        if job.kind == "paint":  # the object keeps the texture (and run) it had
            if job.previous_run:
                obj[RUN_KEY] = job.previous_run
            elif RUN_KEY in obj:
                del obj[RUN_KEY]
        self.report({"ERROR"}, cli.one_line_error(job.lines, code))
        return {"CANCELLED"}


def _guard(operator, function):
    """Runs function(); a SettingError becomes a one-line error report."""
    try:
        return function()
    except SettingError as e:
        operator.report({"ERROR"}, "texture.cpp: %s" % e)
        return {"CANCELLED"}
    except OSError as e:
        operator.report({"ERROR"}, "texture.cpp: %s" % e)
        return {"CANCELLED"}


def _busy(operator):
    if _active.job is not None:
        operator.report({"ERROR"}, "texture.cpp: a run is in progress (Cancel it first)")
        return True
    return False


def _common_paint_arguments(context):
    prefs = preferences(context)
    s = _settings(context)
    argv = cli.model_arguments(prefs.depth_model, prefs.inpaint_model)
    if s.config_file:
        argv += ["--config", os.path.abspath(bpy.path.abspath(s.config_file))]
    return argv


def _texture_done(context, obj, job):
    texture = os.path.join(job.run_dir, "texture.png")
    if not os.path.isfile(texture):
        raise SettingError("the run finished without %s" % texture)
    uv_name = obj.get(UV_KEY, "")
    if uv_name not in obj.data.uv_layers:
        raise SettingError("the UV map '%s' the texture belongs to is gone" % uv_name)
    material.apply_texture(obj, texture, uv_name)
    obj[RUN_KEY] = job.run_dir
    return "texture.cpp: painted %s (%s)" % (obj.name, job.run_dir)


def _ensure_uv_map(obj, binary, atlas_size, run_dir):
    """The active UV map's name; a mesh without one gets "texture.cpp" from `texture unwrap`."""
    uv_layers = obj.data.uv_layers
    if uv_layers.active is not None:
        return uv_layers.active.name
    base = os.path.join(run_dir, "unwrap-input.obj")
    out = os.path.join(run_dir, "unwrapped.obj")
    mesh_io.export_base_mesh(obj, base)
    result = subprocess.run([binary, "unwrap", base, "-o", out, "--resolution", str(atlas_size)],
                            stdin=subprocess.DEVNULL, capture_output=True, text=True)
    if result.returncode != 0:
        raise SettingError(cli.one_line_error(result.stderr.splitlines(), result.returncode)[len("texture.cpp: "):])
    name = mesh_io.add_unwrapped_uv_map(obj, out, UNWRAPPED_UV_NAME)
    uv_layers.active = uv_layers[name]
    return name


class TEXTURE_CPP_OT_paint(JobOperator, bpy.types.Operator):
    """Paint the active mesh object with texture.cpp (TEXTure): text prompt, multi-view"""

    bl_idname = "texture_cpp.paint"
    bl_label = "Paint"
    bl_options = {"REGISTER"}

    prompt: bpy.props.StringProperty(name="Prompt", description="Text prompt (the panel's when empty)")
    negative_prompt: bpy.props.StringProperty(name="Negative prompt")
    seed: bpy.props.IntProperty(name="Seed", default=0, min=0)

    def _start(self, context):
        s = _settings(context)
        prompt = self.prompt if self.properties.is_property_set("prompt") else s.prompt
        negative = self.negative_prompt if self.properties.is_property_set("negative_prompt") else s.negative_prompt
        seed = self.seed if self.properties.is_property_set("seed") else s.seed
        if not prompt.strip():
            raise SettingError("write a prompt first")
        obj = mesh_object(context)
        binary = cli.find_binary(preferences(context).binary)
        common = _common_paint_arguments(context)
        run_dir = new_run_dir(context, obj, "paint")
        uv_name = _ensure_uv_map(obj, binary, int(s.atlas_size), run_dir)
        mesh_path = os.path.join(run_dir, "input.obj")
        mesh_io.export_painting_mesh(obj, context.evaluated_depsgraph_get(), mesh_path, uv_name)
        argv = [binary, "paint", mesh_path, "-o", run_dir, "--prompt", prompt, "--seed", str(seed), "--progress",
                "json", "--texture-size", s.atlas_size, "--views", s.views]
        if negative:
            argv += ["--negative-prompt", negative]
        if s.fast:
            argv += ["--fast"]
        if s.use_concept:
            if not os.path.isdir(bpy.path.abspath(s.concept_dir)):
                raise SettingError("concept folder '%s' does not exist: fix 'Concept' in the panel" % s.concept_dir)
            argv += ["--concept", os.path.abspath(bpy.path.abspath(s.concept_dir))]
        argv += common
        job = cli.Job(argv, "paint", run_dir)
        job.previous_run = obj.get(RUN_KEY, "")
        obj[RUN_KEY] = run_dir  # set now, so a run Blender did not see end can still be resumed
        obj[UV_KEY] = uv_name
        return self.start(context, job, obj, _texture_done)


class TEXTURE_CPP_OT_resume(JobOperator, bpy.types.Operator):
    """Continue the object's interrupted texture.cpp run"""

    bl_idname = "texture_cpp.resume"
    bl_label = "Resume"

    def _start(self, context):
        obj = mesh_object(context)
        run = object_run(obj)
        if not run_is_resumable(run):
            raise SettingError("the run %s is complete (nothing to resume)" % run)
        with open(os.path.join(run, "run.json"), encoding="utf-8") as f:
            command = json.load(f).get("command", "paint")
        binary = cli.find_binary(preferences(context).binary)
        prefs = preferences(context)
        argv = [binary, command, "--resume", run, "--progress", "json"]
        argv += cli.model_arguments(prefs.depth_model, prefs.inpaint_model)
        return self.start(context, cli.Job(argv, "resume", run), obj, _texture_done)


class TEXTURE_CPP_OT_edit(JobOperator, bpy.types.Operator):
    """Edit the object's texture: text refinement, or repaint around what you drew on it in
    Texture Paint mode (the difference to the run's texture is the scribble)"""

    bl_idname = "texture_cpp.edit"
    bl_label = "Edit"

    prompt: bpy.props.StringProperty(name="Prompt", description="Edit prompt (the panel's when empty)")
    scribbles: bpy.props.BoolProperty(name="Scribbles", default=True,
                                      description="Repaint around what was painted on the texture; off: refine all")

    def _start(self, context):
        s = _settings(context)
        prompt = self.prompt or s.edit_prompt or s.prompt
        if not prompt.strip():
            raise SettingError("write an edit prompt first")
        obj = mesh_object(context)
        source = object_run(obj)
        texture = os.path.join(source, "texture.png")
        mesh_path = os.path.join(source, "input.obj")
        if not os.path.isfile(texture) or not os.path.isfile(mesh_path):
            raise SettingError("the run %s is not complete (Resume it first)" % source)
        binary = cli.find_binary(preferences(context).binary)
        run_dir = new_run_dir(context, obj, "edit")
        argv = [binary, "edit", mesh_path, "--texture", texture, "--prompt", prompt, "-o", run_dir, "--progress",
                "json"]
        if self.scribbles:
            node = material.texture_node(obj)
            if node is None:
                raise SettingError("'%s' has no texture.cpp material to draw scribbles on" % obj.name)
            scribble = os.path.join(run_dir, "scribble.png")
            material.save_image_copy(node.image, scribble)
            argv += ["--scribble", scribble]
        argv += cli.model_arguments(preferences(context).depth_model, preferences(context).inpaint_model)
        return self.start(context, cli.Job(argv, "edit", run_dir), obj, _texture_done)


class TEXTURE_CPP_OT_learn(JobOperator, bpy.types.Operator):
    """Learn a concept (texture transfer) from the selected textured object; later paints can use it"""

    bl_idname = "texture_cpp.learn"
    bl_label = "Learn concept"

    steps: bpy.props.IntProperty(name="Steps", default=1000, min=1)

    def _start(self, context):
        obj = mesh_object(context)
        image = material.any_image_texture(obj)
        if image is None or not obj.data.uv_layers.active:
            raise SettingError("'%s' has no image texture on a UV map to learn from" % obj.name)
        prefs = preferences(context)
        binary = cli.find_binary(prefs.binary)
        concept = new_run_dir(context, obj, "concept")
        source = os.path.join(concept + "-source")
        os.makedirs(source, exist_ok=True)
        png = os.path.join(source, "texture.png")
        material.save_image_copy(image, png)
        mesh_path = os.path.join(source, "mesh.obj")
        uv_name = obj.get(UV_KEY, "") if obj.get(UV_KEY, "") in obj.data.uv_layers else obj.data.uv_layers.active.name
        mesh_io.export_painting_mesh(obj, context.evaluated_depsgraph_get(), mesh_path, uv_name)
        with open(os.path.join(source, "mesh.mtl"), "w", encoding="utf-8") as f:
            f.write("newmtl texture\nKd 1 1 1\nmap_Kd texture.png\n")
        with open(mesh_path, encoding="utf-8") as f:
            text = f.read()
        with open(mesh_path, "w", encoding="utf-8") as f:
            f.write("mtllib mesh.mtl\nusemtl texture\n" + text)
        shutil.rmtree(concept)  # texture learn makes it
        argv = [binary, "learn", mesh_path, "-o", concept, "--steps", str(self.steps)]
        argv += cli.model_arguments(prefs.depth_model, "")
        if _settings(context).config_file:  # e.g. transfer.dataset_images_per_direction
            argv += ["--config", os.path.abspath(bpy.path.abspath(_settings(context).config_file))]

        def done(context, obj, job):
            s = _settings(context)
            s.concept_dir = concept
            s.use_concept = True
            return "texture.cpp: learnt a concept from %s (%s)" % (obj.name, concept)

        return self.start(context, cli.Job(argv, "learn", concept), obj, done)


class TEXTURE_CPP_OT_cancel(bpy.types.Operator):
    """Stop the texture.cpp run after the current view (again: now); Resume continues it"""

    bl_idname = "texture_cpp.cancel"
    bl_label = "Cancel"

    def execute(self, context):
        if _active.job is None:
            self.report({"INFO"}, "texture.cpp: nothing is running")
            return {"CANCELLED"}
        _active.job.interrupt()
        return {"FINISHED"}


classes = (TEXTURE_CPP_OT_paint, TEXTURE_CPP_OT_resume, TEXTURE_CPP_OT_edit, TEXTURE_CPP_OT_learn,
           TEXTURE_CPP_OT_cancel)


def register():
    global _previews
    import bpy.utils.previews
    _previews = bpy.utils.previews.new()
    for c in classes:
        bpy.utils.register_class(c)


def unregister():
    global _previews
    if _active.job is not None:
        _active.job.interrupt()
        _active.job = None
    for c in reversed(classes):
        bpy.utils.unregister_class(c)
    if _previews is not None:
        bpy.utils.previews.remove(_previews)
        _previews = None
