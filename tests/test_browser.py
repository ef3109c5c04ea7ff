"""The recordings in a real browser: Rerun's web viewer serves a trial, headless Chromium shows it, we check the pixels.

What a person would see: the ``rerun`` binary shipped in the Python package
serves the file (``--serve-web``) and the web viewer page (WebGL: WebGPU does
not run on a software rasteriser); Debian's Chromium opens the page, driven
over ``--remote-debugging-pipe`` with the Chrome DevTools Protocol (a small
client below, standard library only: no driver download). The checks wait on
the page's pixels, never on a clock: a screenshot is taken every few seconds
until the panels are populated (or a generous time-out passes).

Checks, on a 1600 x 1000 viewport, by colour counts in the panels' regions:

* a handover and a pick-and-place ``.rrd`` of the real pipeline (a trial of
  the bundled cohort, simulated robot included), opened as ``carefulness
  view`` opens it (with the folder's ``trials.rbl``): the person's 3D view shows
  the path in the leading-belief colours; the robot's 3D view shows the grey
  robot and the object's colour; each plot column shows its series' colours;
  the text column is not blank. Screenshots at the start, the middle and the
  end of the trial (the time cursor moved with the keyboard).
* an ``.mcap`` trial log: Rerun's default view shows the motion (the points of
  the path) without any clicking.

``CAREFULNESS_SCREENSHOTS=DIR`` keeps the screenshots in DIR. The test is
skipped, saying why, only where no Chromium is installed (``.ci/run``
installs Debian's ``chromium`` where it is missing).
"""

from __future__ import annotations

import base64
import json
import os
import select
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.parse
import urllib.request
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
WIDTH, HEIGHT = 1600, 1000
#: The longest wait for the data to show [s] (35 to 60 s were seen on 2 busy cores).
LOAD_TIMEOUT_S = 300.0
#: How long a key press may take to show before it is pressed again [s].
PRESS_RETRY_S = 40.0
#: Keys as (key, code, Windows virtual key code) for CDP's Input.dispatchKeyEvent.
SPACE, RIGHT = (" ", "Space", 32), ("ArrowRight", "ArrowRight", 39)
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="no Chromium installed (Debian: apt-get install chromium)")


def rerun_binary() -> Path:
    """The ``rerun`` executable inside the rerun-sdk package (``rerun_cli/rerun``), not the Python wrapper."""
    import rerun_cli

    return Path(rerun_cli.__file__).parent / "rerun"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class Chromium:
    """Headless Chromium driven over ``--remote-debugging-pipe`` (CDP messages: JSON, NUL-terminated, fds 3 and 4)."""

    def __init__(self, profile: Path) -> None:
        to_r, to_w = os.pipe()
        from_r, from_w = os.pipe()
        args = [
            str(CHROMIUM), "--headless=new", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
            "--disable-quic", "--no-first-run", "--disable-background-networking", "--disable-component-update",
            "--disable-sync", "--disable-gpu-sandbox", f"--user-data-dir={profile}", "--remote-debugging-pipe",
            f"--window-size={WIDTH},{HEIGHT}", "about:blank",
        ]

        def child() -> None:
            os.dup2(to_r, 3)
            os.dup2(from_w, 4)

        self._log = open(profile / "chromium.log", "wb")  # noqa: SIM115 - closed in close()
        self.proc = subprocess.Popen(args, pass_fds=(3, 4, to_r, from_w), preexec_fn=child,  # noqa: PLW1509
                                     stdin=subprocess.DEVNULL, stdout=self._log, stderr=self._log)
        os.close(to_r)
        os.close(from_w)
        self._w, self._r = to_w, from_r
        self._buf = b""
        self._id = 0
        self._session: str | None = None

    def _message(self, timeout: float) -> dict:
        deadline = time.monotonic() + timeout
        while b"\0" not in self._buf:
            left = deadline - time.monotonic()
            if left <= 0 or self.proc.poll() is not None:
                raise RuntimeError("no answer from Chromium")
            if select.select([self._r], [], [], left)[0]:
                chunk = os.read(self._r, 1 << 20)
                if not chunk:
                    raise RuntimeError("Chromium closed its pipe")
                self._buf += chunk
        msg, self._buf = self._buf.split(b"\0", 1)
        return json.loads(msg)

    def call(self, method: str, params: dict | None = None, *, browser: bool = False, timeout: float = 120) -> dict:
        self._id += 1
        msg: dict = {"id": self._id, "method": method, "params": params or {}}
        if self._session and not browser:
            msg["sessionId"] = self._session
        os.write(self._w, json.dumps(msg).encode() + b"\0")
        while True:
            answer = self._message(timeout)
            if answer.get("id") == self._id:
                if "error" in answer:
                    raise RuntimeError(f"{method}: {answer['error']}")
                return answer.get("result", {})

    def open(self, url: str) -> None:
        target = self.call("Target.createTarget", {"url": "about:blank"}, browser=True)["targetId"]
        self._session = self.call("Target.attachToTarget", {"targetId": target, "flatten": True},
                                  browser=True)["sessionId"]
        self.call("Emulation.setDeviceMetricsOverride",
                  {"width": WIDTH, "height": HEIGHT, "deviceScaleFactor": 1, "mobile": False})
        self.call("Page.enable")
        self.call("Page.navigate", {"url": url})

    def key(self, key: str, code: str, vk: int) -> None:
        for kind in ("keyDown", "keyUp"):
            self.call("Input.dispatchKeyEvent", {"type": kind, "key": key, "code": code, "windowsVirtualKeyCode": vk})

    def screenshot(self) -> np.ndarray:
        """The page as an RGB array (H, W, 3)."""
        from io import BytesIO

        from PIL import Image

        png = base64.b64decode(self.call("Page.captureScreenshot", {"format": "png"})["data"])
        return np.asarray(Image.open(BytesIO(png)).convert("RGB"))

    def close(self) -> None:
        try:
            self.call("Browser.close", browser=True, timeout=10)
        except RuntimeError:
            pass
        try:
            self.proc.wait(15)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        os.close(self._w)
        os.close(self._r)
        self._log.close()


class Viewer:
    """``rerun --serve-web`` of some files on free loopback ports, and Chromium on its page."""

    def __init__(self, files: list[Path], workdir: Path) -> None:
        self.web, self.grpc = free_port(), free_port()
        env = {**os.environ, "HOME": str(workdir), "XDG_CACHE_HOME": str(workdir / "cache"),
               "XDG_CONFIG_HOME": str(workdir / "config"), "XDG_DATA_HOME": str(workdir / "data"),
               "RERUN_ANALYTICS": "0"}
        self._log = open(workdir / "rerun.log", "wb")  # noqa: SIM115 - closed in close()
        self.server = subprocess.Popen(
            [str(rerun_binary()), "--serve-web", "--bind", "127.0.0.1", "--web-viewer-port", str(self.web),
             "--port", str(self.grpc), *map(str, files)],
            stdout=self._log, stderr=subprocess.STDOUT, env=env)
        deadline = time.monotonic() + 60
        while True:  # the page is up when it answers, not after a sleep
            try:
                urllib.request.urlopen(f"http://127.0.0.1:{self.web}/", timeout=5).read()
                break
            except OSError:
                if time.monotonic() > deadline or self.server.poll() is not None:
                    raise RuntimeError(f"rerun --serve-web did not start: {(workdir / 'rerun.log').read_text()}")
                time.sleep(0.5)
        (workdir / "chromium").mkdir(exist_ok=True)
        self.browser = Chromium(workdir / "chromium")
        source = urllib.parse.quote(f"rerun+http://127.0.0.1:{self.grpc}/proxy", safe="")
        self.browser.open(f"http://127.0.0.1:{self.web}/?url={source}&renderer=webgl")

    def wait_for(self, ready, what: str, timeout: float = LOAD_TIMEOUT_S) -> np.ndarray:
        """Screenshots until ``ready(image)`` holds; fails with the last one's path after ``timeout`` [s]."""
        deadline = time.monotonic() + timeout
        image = np.zeros((HEIGHT, WIDTH, 3), dtype=np.uint8)
        while True:
            try:
                image = self.browser.screenshot()
            except RuntimeError as exc:  # the page is still being replaced by the navigation
                if "Not attached" not in str(exc) or time.monotonic() > deadline:
                    raise
                time.sleep(2)
                continue
            if ready(image):
                return image
            if time.monotonic() > deadline:
                path = keep(image, f"timeout-{what}")
                pytest.fail(f"{what}: the page did not show it within {timeout:.0f} s (last screenshot {path})")
            time.sleep(3)

    def press(self, key: tuple[str, str, int], ready, what: str) -> np.ndarray:
        """Press ``key`` (key, code, virtual key code) on the viewer's canvas until ``ready(screenshot)`` holds.

        The canvas is given the keyboard focus first (the viewer reads keys only there). A press the page
        has not shown within :data:`PRESS_RETRY_S` is pressed again (one was seen lost on 2 busy cores);
        ``ready`` compares with the screenshot from before the first press, so a press that only showed
        late and a second one that undid it both leave ``ready`` false, and the next press sets it.
        """
        deadline = time.monotonic() + LOAD_TIMEOUT_S
        presses = 0
        while True:
            self.browser.call("Runtime.evaluate", {"expression": "document.getElementById('the_canvas_id')?.focus()"})
            self.browser.key(*key)
            presses += 1
            left = deadline - time.monotonic()
            if left <= PRESS_RETRY_S:
                return self.wait_for(ready, f"{what} ({presses} presses)", max(left, 1.0))
            try:
                return self.wait_for(ready, what, PRESS_RETRY_S)
            except pytest.fail.Exception:
                continue

    def step(self, before: np.ndarray) -> np.ndarray:
        """Press the right arrow (one time step) until the time field shows another time."""
        return self.press(RIGHT, lambda im: changed(im, before, TIME_FIELD), "a time step")

    def close(self) -> None:
        self.browser.close()
        self.server.terminate()
        try:
            self.server.wait(15)
        except subprocess.TimeoutExpired:
            self.server.kill()
            self.server.wait()
        self._log.close()


def keep(image: np.ndarray, name: str) -> Path:
    """Write a screenshot to ``$CAREFULNESS_SCREENSHOTS`` (else a temporary folder); returns its path."""
    from PIL import Image

    folder = Path(os.environ.get("CAREFULNESS_SCREENSHOTS") or tempfile.mkdtemp(prefix="carefulness-shots-"))
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.png"
    Image.fromarray(image).save(path)
    return path


# ---------------------------------------------------------------------------- pixel checks


def near(image: np.ndarray, rgb: tuple[int, int, int], tol: int = 40) -> np.ndarray:
    """Mask of the pixels within ``tol`` (per channel) of a colour."""
    return (np.abs(image.astype(np.int32) - np.array(rgb)) <= tol).all(axis=-1)


def region(image: np.ndarray, x0: float, x1: float, y0: float, y1: float) -> np.ndarray:
    """A region given as fractions of the width and height."""
    h, w = image.shape[:2]
    return image[int(y0 * h):int(y1 * h), int(x0 * w):int(x1 * w)]


def busy(part: np.ndarray) -> float:
    """Fraction of pixels that are neither the background nor near-white/near-grey flat: a blank panel is ~0."""
    gray = part.astype(np.int32).mean(axis=-1)
    return float((np.abs(gray - np.median(gray)) > 25).mean())


#: The time panel's play button and current-time field: their columns (fractions of the viewport's width),
#: on the row of controls just below the panel's top edge (:func:`time_controls`).
PLAY_BUTTON = (0.006, 0.024)
TIME_FIELD = (0.165, 0.29)
#: The colour of the line along the time panel's top edge, and the controls' rows below it [px].
PANEL_EDGE = (223, 223, 223)
CONTROL_ROWS = (5, 25)


def time_panel_top(image: np.ndarray) -> int:
    """The row of the time panel's top edge: the highest full-width line of :data:`PANEL_EDGE` in the lower half.

    The viewer does not always give the time panel the same height (it was seen 100 px taller on one page
    load of the same recording and blueprint), so its controls are found, not assumed at a fixed height.
    """
    h = image.shape[0]
    lower = image[h // 2:h - CONTROL_ROWS[1]].astype(np.int32)
    edge = (np.abs(lower - np.array(PANEL_EDGE)) <= 2).all(axis=-1).mean(axis=1) >= 0.9
    rows = np.flatnonzero(edge)
    return h // 2 + int(rows[0]) if rows.size else int(0.85 * h)


def time_controls(image: np.ndarray, columns: tuple[float, float]) -> np.ndarray:
    """The pixels of one time-panel control (:data:`PLAY_BUTTON`, :data:`TIME_FIELD`)."""
    top, w = time_panel_top(image), image.shape[1]
    return image[top + CONTROL_ROWS[0]:top + CONTROL_ROWS[1], int(columns[0] * w):int(columns[1] * w)]


def changed(image: np.ndarray, before: np.ndarray, control: tuple[float, float]) -> bool:
    """Whether a time-panel control looks different in ``image`` than in ``before``."""
    return not np.array_equal(time_controls(image, control), time_controls(before, control))


def moved(image: np.ndarray, before: np.ndarray, where: tuple[float, float, float, float]) -> int:
    """Pixels of a region that changed clearly between two screenshots."""
    diff = np.abs(region(image, *where).astype(np.int32) - region(before, *where).astype(np.int32)).max(axis=-1)
    return int((diff > 40).sum())


def saturated(part: np.ndarray) -> int:
    """Pixels with a clear colour (not grey, white or black): data drawn on the viewer's grey UI."""
    p = part.astype(np.int32)
    return int(((p.max(axis=-1) - p.min(axis=-1)) > 60).sum())


def robot_grey(part: np.ndarray) -> int:
    """Pixels of the robot's shaded grey (its shapes are (200, 200, 210), lit): grey, darker than the background."""
    p = part.astype(np.int32)
    mean = p.mean(axis=-1)
    return int((((p.max(axis=-1) - p.min(axis=-1)) < 22) & (mean > 80) & (mean < 215)).sum())


def count(part: np.ndarray, rgb: tuple[int, int, int], tol: int = 40) -> int:
    return int(near(part, rgb, tol).sum())


# The trial blueprint (record._blueprint) at 1600 x 1000: three columns of shares 4 : 3 : 3 below a 30 px top
# bar and above the time panel (about the bottom 15 %). Regions are conservative insets of the panels.
PERSON_3D = (0.01, 0.39, 0.06, 0.30)
ROBOT_3D = (0.01, 0.39, 0.36, 0.80)
X_PLOT = (0.41, 0.69, 0.06, 0.30)
XDOT_PLOT = (0.41, 0.69, 0.33, 0.55)
BELIEF_PLOT = (0.41, 0.69, 0.58, 0.80)
TORQUE_PLOT = (0.71, 0.99, 0.06, 0.36)
TILT_PLOT = (0.71, 0.99, 0.40, 0.58)
TEXT = (0.71, 0.99, 0.62, 0.80)


def trial_checks(image: np.ndarray) -> dict[str, bool]:
    """Which panels of a trial recording show what they should (see the module docstring)."""
    from carefulness.record import CLASSIFIER_COLORS, COLORS

    person, robot = region(image, *PERSON_3D), region(image, *ROBOT_3D)
    path_pixels = count(person, COLORS["careful"]) + count(person, COLORS["not_careful"])
    grey = robot_grey(robot)
    belief = region(image, *BELIEF_PLOT)
    return {
        "person 3D: the path in leader colours": path_pixels > 300,
        # the robot is not in the person's view: the grey there is at most the path's not-yet-decided start,
        # whose size depends on how the view frames the path (about 100 to 700 pixels), far below a robot's
        "robot 3D: the robot": grey > 5000 and robot_grey(person) < 2000,
        "x plot: a dark series": count(region(image, *X_PLOT), (60, 60, 60), 30) > 150,
        "xdot plot: measured and both models": all(
            count(region(image, *XDOT_PLOT), c, 45) > 60 for c in (COLORS["careful"], COLORS["not_careful"])),
        "beliefs: the paper classifier's colour": count(belief, CLASSIFIER_COLORS["paper"], 40) > 60,
        "torques: several series": sum(
            count(region(image, *TORQUE_PLOT), c, 35) > 40
            for c in ((31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40))) >= 3,
        "tilt plot: not blank": busy(region(image, *TILT_PLOT)) > 0.005,
        "text: not blank": busy(region(image, *TEXT)) > 0.005,
    }


def object_pixels(image: np.ndarray, rgba: tuple[int, int, int, int]) -> int:
    """Pixels of the object's hue in the robot view (drawn see-through, so only its hue is checked, loosely)."""
    part = region(image, *ROBOT_3D).astype(np.int32)
    want = np.array(rgba[:3])
    # The colour blended with the light background: the same direction from white.
    d = 255 - part
    w = 255 - want
    cos = (d * w).sum(axis=-1) / (np.linalg.norm(d, axis=-1) * np.linalg.norm(w) + 1e-9)
    return int(((cos > 0.97) & (np.linalg.norm(d, axis=-1) > 40)).sum())


# ---------------------------------------------------------------------------- recordings


PARTICIPANTS = ("p01", "p07")


@pytest.fixture(scope="module")
def results(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A results folder with the replays of p01 (handover) and p07 (pick and place) of the bundled cohort:
    the workflow run for just those targets on a copy of the two (p01 trains the paper's fold), with the small
    selection grids of the workflow tests. Never the repository's own ``results/``, which may be stale."""
    from _workflow import SMALL, SPLIT, env, participants_tsv

    base = tmp_path_factory.mktemp("browser")
    logs = base / "logs"
    for p in PARTICIPANTS:
        shutil.copytree(REPO / "logs" / p, logs / p)
    participants_tsv(logs, PARTICIPANTS)
    out = base / "results"
    targets = [f"replay/{p}" for p in PARTICIPANTS] + [f"predictions/{p}.parquet" for p in PARTICIPANTS]
    bin_dir = Path(sys.executable).parent
    proc = subprocess.run([str(bin_dir / "snakemake"), "--cores", "2", "--nolock", "--quiet", "--directory",
                           str(REPO), "--config", f"logs={logs}", f"results={out}", SPLIT, *SMALL, "--",
                           *[str(out / t) for t in targets]],
                          cwd=REPO, env=env(), capture_output=True, text=True, timeout=1800, check=False)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return out


def _robot_trial(tmp_path: Path, results: Path, participant: str, obj: str, condition: str) -> tuple[Path, float]:
    """One trial of the bundled cohort through the real pipeline's recording (classifiers and simulated robot)."""
    from carefulness.pipeline.robot import robot_participant

    replay = results / "replay" / participant
    pred = results / "predictions" / f"{participant}.parquet"
    one = tmp_path / "replay" / participant / obj / condition
    one.mkdir(parents=True)
    src = sorted((replay / obj / condition).glob("*.parquet"))[0]
    shutil.copy(src, one / src.name)
    from carefulness.config import load

    import polars as pl

    cfg = load(REPO / "workflow" / "config.yaml")
    # the predictions of that trial only: the robot stage checks that the replay folder holds exactly them
    one_pred = tmp_path / "predictions.parquet"
    pl.read_parquet(pred).filter((pl.col("object") == obj) & (pl.col("condition") == condition)
                                 & (pl.col("trial") == src.stem)).write_parquet(one_pred)
    robot_participant(tmp_path / "replay" / participant, one_pred, cfg, tmp_path / "rrd", tmp_path / "robot.parquet")
    (rrd,) = (tmp_path / "rrd").rglob("*.rrd")
    import polars as pl

    steps = pl.read_parquet(one / src.name)
    return rrd, float(steps["t"][-1])


@pytest.mark.parametrize(("participant", "obj", "condition"),
                         [("p01", "red-cup", "full"), ("p07", "blue-mug", "full")],
                         ids=["handover", "pick-place"])
def test_trial_recording_in_the_browser(tmp_path: Path, results: Path, participant: str, obj: str,
                                       condition: str) -> None:
    from carefulness.config import load
    from carefulness.record import ObjectShape

    rrd, t_motion = _robot_trial(tmp_path, results, participant, obj, condition)
    shape = ObjectShape.from_config(obj, load(REPO / "workflow" / "config.yaml")["objects"][obj])
    # As `carefulness view` opens it: the recording with its folder's blueprint (trials.rbl).
    viewer = Viewer([rrd, tmp_path / "rrd" / "trials.rbl"], tmp_path)
    name = f"{participant}-{obj}-{condition}"
    try:
        end = viewer.wait_for(lambda im: all(trial_checks(im).values()), f"{name} panels")
        keep(end, f"{name}-end")
        checks = trial_checks(end)
        assert all(checks.values()), checks
        assert object_pixels(end, shape.color) > 80, "the object is not drawn in its own colour"
        # The start: pause (the play button changes), then step once past the end (the cursor wraps to the
        # start).
        paused = viewer.press(SPACE, lambda im: changed(im, end, PLAY_BUTTON), f"{name} pause")
        # One step past the end wraps the cursor to the start (waited for on the page: the time field changes).
        start = viewer.step(paused)
        keep(start, f"{name}-start")
        shots = {"start": start}
        # Then play and pause: in the person's motion (the robot waits), and once the robot has moved the
        # object (its view changed from the start's: waited for on the page). The viewer takes no mouse
        # input here and a key step is 20 ms, so where it pauses is approximate: the time field in each
        # screenshot says where.
        playing = viewer.press(SPACE, lambda im: changed(im, start, TIME_FIELD), f"{name} playing")
        time.sleep(0.5 * t_motion)
        shots["person-middle"] = viewer.press(SPACE, lambda im: changed(im, playing, PLAY_BUTTON), f"{name} pause")
        keep(shots["person-middle"], f"{name}-person-middle")
        moving = viewer.press(SPACE, lambda im: moved(im, start, ROBOT_3D) > 20000, f"{name} the robot moving")
        shots["middle"] = viewer.press(SPACE, lambda im: changed(im, moving, PLAY_BUTTON), f"{name} pause")
        keep(shots["middle"], f"{name}-middle")
        # The robot stands posed and waiting from the start: robot pixels in every screenshot.
        for label, image in shots.items():
            assert robot_grey(region(image, *ROBOT_3D)) > 5000, label
    finally:
        viewer.close()


def test_mcap_trial_log_shows_the_motion(tmp_path: Path) -> None:
    from carefulness.io import mcap, read_trial
    from carefulness.io.layout import identity_from_path

    src = REPO / "logs" / "p07" / "blue-mug" / "full" / "1.csv"
    trial = read_trial(src, body="cup", identity=identity_from_path(src, REPO / "logs"), task="pick-place")
    path = tmp_path / "1.mcap"
    mcap.write_trial(trial, path, raw=src.read_bytes(), raw_name=src.name)
    check = subprocess.run([str(rerun_binary()), "mcap", "check", str(path)], capture_output=True, text=True,
                           timeout=120, check=False)
    assert check.returncode == 0, check.stdout + check.stderr
    viewer = Viewer([path], tmp_path)
    try:
        # Rerun's default view of the file: a 3D view with the path's points, drawn in a (saturated) colour on
        # the grey grid; the empty view has no saturated pixels there.
        image = viewer.wait_for(lambda im: saturated(region(im, 0.15, 0.8, 0.08, 0.72)) > 300, "mcap motion")
        keep(image, "mcap-p07-blue-mug-full-1")
    finally:
        viewer.close()


if __name__ == "__main__":  # pragma: no cover - by hand: python tests/test_browser.py FILE... (keeps screenshots)
    with tempfile.TemporaryDirectory() as d:
        v = Viewer([Path(a) for a in sys.argv[1:]], Path(d))
        try:
            keep(v.wait_for(lambda im: busy(im) > 0.05, "by-hand"), "by-hand")
        finally:
            v.close()
