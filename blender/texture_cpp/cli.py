"""Runs the texture.cpp command line: finding the binary, building argv, and a child process
whose `--progress json` lines (docs/PAINTING.md "Progress for front ends") are read by a
thread, so Blender's UI never waits on a pipe. No bpy here: this is plain Python."""

import json
import os
import queue
import shutil
import signal
import subprocess
import threading

ADDON_DIR = os.path.dirname(os.path.abspath(__file__))
# The build (and `cmake --install`) writes the path of its `texture` binary here, so an add-on
# installed from the zip that the build made finds the binary that made it.
BINARY_HINT_FILE = os.path.join(ADDON_DIR, "binary_path.txt")

SETTINGS_HINT = "Edit > Preferences > Add-ons > texture.cpp"


class SettingError(Exception):
    """A problem the user fixes in the add-on's preferences or the panel; the message says which."""


def _executable(path):
    return bool(path) and os.path.isfile(path) and os.access(path, os.X_OK)


def find_binary(preference=""):
    """The `texture` executable: the preference when set, else one beside the add-on's install
    (the folder it was installed from, or the build that packed it), else `texture` on PATH."""
    if preference:
        path = os.path.abspath(os.path.expanduser(preference))
        if not _executable(path):
            raise SettingError(
                "texture.cpp binary '%s' is not an executable file: fix 'Binary' in %s" % (preference, SETTINGS_HINT))
        return path
    candidates = []
    folder = ADDON_DIR
    for _ in range(4):  # e.g. PREFIX/share/texture/blender/texture_cpp -> PREFIX/bin/texture
        folder = os.path.dirname(folder)
        candidates += [os.path.join(folder, "texture"), os.path.join(folder, "bin", "texture")]
    if os.path.isfile(BINARY_HINT_FILE):
        with open(BINARY_HINT_FILE, encoding="utf-8") as f:
            candidates.insert(0, f.read().strip())
    for path in candidates:
        if _executable(path):
            return path
    on_path = shutil.which("texture")
    if on_path:
        return on_path
    raise SettingError("texture.cpp binary not found (not beside the add-on, not on PATH): set 'Binary' in %s" %
                       SETTINGS_HINT)


def model_arguments(depth_model="", inpaint_model=""):
    """--depth-model / --inpaint-model for the preferences that are set (else the CLI's default,
    the Hugging Face cache). A value that names a folder must exist."""
    argv = []
    for flag, value, setting in (("--depth-model", depth_model, "Depth model"),
                                 ("--inpaint-model", inpaint_model, "Inpainting model")):
        if not value:
            continue
        path = os.path.expanduser(value)
        looks_like_folder = os.path.isabs(path) or path.startswith(".") or os.path.exists(path)
        if looks_like_folder and not os.path.isdir(path):
            raise SettingError("%s folder '%s' does not exist: fix '%s' in %s" % (setting, value, setting, SETTINGS_HINT))
        argv += [flag, os.path.abspath(path) if looks_like_folder else value]
    return argv


def one_line_error(lines, returncode):
    """The CLI's own one-line error ("error: PATH: problem"), with the setting to fix when it is
    about a model; else the last line it wrote."""
    errors = [l for l in lines if l.startswith("error:")]
    text = errors[-1] if errors else (lines[-1] if lines else "texture.cpp exited with code %d" % returncode)
    text = text.strip().splitlines()[0] if text.strip() else text
    for word, setting in (("depth", "Depth model"), ("inpaint", "Inpainting model"), ("concept", "Concept folder")):
        if errors and word in text.lower() and ("model" in text.lower() or word == "concept"):
            where = "the panel" if word == "concept" else SETTINGS_HINT
            return "texture.cpp: %s (check '%s' in %s)" % (text, setting, where)
    return "texture.cpp: " + text


class Job:
    """One `texture` child process. Its stderr (progress JSON and messages) and stdout are read
    by threads into a queue; poll() takes what arrived, without blocking."""

    def __init__(self, argv, kind, run_dir, env=None):
        self.argv = list(argv)
        self.kind = kind  # "paint", "resume", "edit", "learn", "unwrap"
        self.run_dir = run_dir
        self.last_event = None  # the latest --progress json object
        self.latest_image = None  # the latest view image ("view" events)
        self.lines = []  # text lines (not JSON), stderr and stdout
        self.interrupts = 0
        self.previous_run = ""  # the object's run before this one (restored when this one fails)
        self._queue = queue.Queue()
        child_env = dict(os.environ if env is None else env)
        child_env.setdefault("OMP_WAIT_POLICY", "PASSIVE")  # do not spin against Blender's own threads
        self.process = subprocess.Popen(self.argv, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                        stderr=subprocess.PIPE, env=child_env, text=True, encoding="utf-8",
                                        errors="replace", bufsize=1)
        self._readers = [threading.Thread(target=self._read, args=(stream,), daemon=True)
                         for stream in (self.process.stderr, self.process.stdout)]
        for reader in self._readers:
            reader.start()

    def _read(self, stream):
        for line in stream:
            self._queue.put(line.rstrip("\n"))

    def poll(self):
        """Takes the lines that arrived; returns the exit code once the process has ended and
        everything it wrote has been read, else None."""
        self._drain()
        code = self.process.poll()
        if code is None:
            return None
        for reader in self._readers:
            reader.join(timeout=5)
        self._drain()
        return code

    def wait(self, on_update=None, interval=0.2):
        """Blocks until the process ends (background mode); on_update(job) after each batch."""
        while True:
            code = self.poll()
            if on_update:
                on_update(self)
            if code is not None:
                return code
            try:
                self.process.wait(timeout=interval)
            except subprocess.TimeoutExpired:
                pass

    def _drain(self):
        while True:
            try:
                line = self._queue.get_nowait()
            except queue.Empty:
                return
            if line.startswith("{"):
                try:
                    event = json.loads(line)
                except ValueError:
                    event = None
                if isinstance(event, dict) and "event" in event:
                    self.last_event = event
                    if event["event"] == "view" and event.get("image"):
                        self.latest_image = event["image"]
                    continue
            if line.strip():
                self.lines.append(line)

    def interrupt(self):
        """The first call asks texture.cpp to stop after the current view (Ctrl-C); the second to
        stop now. Either way the run folder keeps its last checkpoint, so it can be resumed."""
        if self.process.poll() is not None:
            return
        self.interrupts += 1
        self.process.send_signal(signal.SIGINT)

    def stopped(self):
        """The run ended before its last view (Cancel, Esc, Ctrl-C): its folder can be resumed."""
        event = self.last_event.get("event") if self.last_event else None
        return event == "stopped" or (self.interrupts > 0 and event != "done")

    def status_lines(self):
        """The status in two short lines for the panel: where it is, and how long."""
        e = self.last_event or {}
        where = "Starting %s..." % self.kind
        if e.get("event") == "step":
            where = "View %d/%d, step %d/%d" % (e["view"], e["views"], e["step"], e["steps"])
        elif e.get("event") in ("view", "start"):
            where = "View %d/%d done" % (e.get("view", e.get("views_done", 0)), e["views"])
        when = "%.0f%%, elapsed %s" % (100.0 * e.get("fraction", 0.0), format_seconds(e.get("elapsed", 0.0)))
        if e.get("eta") is not None:
            when += ", left %s" % format_seconds(e["eta"])
        if self.interrupts == 1:
            when = "Stopping after this view..."
        return where, when

    def status_text(self):
        e = self.last_event
        if not e:
            return "texture.cpp: starting %s..." % self.kind
        text = "texture.cpp %s: %3.0f%%" % (self.kind, 100.0 * e.get("fraction", 0.0))
        if e.get("event") == "step":
            text += ", view %d/%d step %d/%d" % (e["view"], e["views"], e["step"], e["steps"])
        elif e.get("event") == "view":
            text += ", view %d/%d done" % (e["view"], e["views"])
        text += ", elapsed %s" % format_seconds(e.get("elapsed", 0.0))
        if e.get("eta") is not None and e.get("event") not in ("done", "stopped"):
            text += ", left %s" % format_seconds(e["eta"])
        if self.interrupts == 1:
            text += " (stopping after this view; Cancel again to stop now)"
        return text


def format_seconds(seconds):
    seconds = int(round(max(0.0, seconds)))
    if seconds >= 3600:
        return "%dh%02dm" % (seconds // 3600, seconds // 60 % 60)
    if seconds >= 60:
        return "%dm%02ds" % (seconds // 60, seconds % 60)
    return "%ds" % seconds
