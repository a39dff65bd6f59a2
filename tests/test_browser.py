"""The Meshcat pages in a real browser: headless Chromium driven by Selenium.

The README's test command installs Debian's ``chromium`` and
``chromium-driver`` when they are missing (and pip's ``selenium`` comes with
the test extra); these tests skip, saying why, only when that install
failed. One test opens a replay file and checks that its canvas draws the
robot and that the camera follows it; one does the same for a Go1's
replay (its meshes); the other starts ``runner-drake live``, clicks Push
right in Meshcat's control panel and reads what the command says it did.
"""

import os
import queue
import re
import shutil
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"
# WebGL without a GPU: SwiftShader draws Meshcat's canvas on the CPU.
CHROMIUM_ARGS = ("--headless=new", "--no-sandbox", "--use-gl=swiftshader",
                 "--enable-unsafe-swiftshader", "--window-size=800,600")


def _browser_or_reason():
    try:
        import selenium  # noqa: F401
    except ImportError:
        return None, "selenium is missing: pip install -e '.[test]' installs it"
    for path, package in ((CHROMIUM, "chromium"), (CHROMEDRIVER, "chromium-driver")):
        if not (Path(path).exists() or shutil.which(Path(path).name)):
            return None, (f"{path} is missing: the README test command installs Debian's "
                          f"{package} (apt-get install -y chromium chromium-driver)")
    return True, None


@pytest.fixture(scope="module")
def browser():
    """A headless Chromium (Selenium 4) whose console log can be read."""
    ok, reason = _browser_or_reason()
    if not ok:
        pytest.skip(reason)
    from selenium import webdriver
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service
    options = Options()
    options.binary_location = CHROMIUM if Path(CHROMIUM).exists() else shutil.which("chromium")
    for arg in CHROMIUM_ARGS:
        options.add_argument(arg)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver_path = CHROMEDRIVER if Path(CHROMEDRIVER).exists() else shutil.which("chromedriver")
    driver = webdriver.Chrome(service=Service(driver_path), options=options)
    driver.set_page_load_timeout(60)
    yield driver
    driver.quit()


def _wait(condition, timeout, what):
    """Polls ``condition()`` until it is truthy (a failure guard, not a
    pass condition: the tests check what happened, not how fast)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.1)
    raise AssertionError(f"timed out waiting for {what}")


def _severe_errors(driver):
    """SEVERE console entries (JavaScript errors) since the last read."""
    return [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]


def _screenshot(driver) -> np.ndarray:
    from io import BytesIO
    from PIL import Image
    png = driver.get_screenshot_as_png()
    return np.asarray(Image.open(BytesIO(png)).convert("RGB")).astype(int)


def _robot_pixels(image) -> int:
    """Pixels of the torso's orange (the URDF's colour, lit or shaded)."""
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    return int(np.sum((r > 150) & (r - b > 90) & (g > 0.35 * r) & (g < 0.8 * r)))


def _follow(driver):
    return driver.execute_script("return window.runner_drake_follow || null")


def _camera_offset(driver):
    """The camera's position minus its target (three.js axes: y up)."""
    return np.array(driver.execute_script(
        "const c = viewer.camera.position, t = viewer.controls.target;"
        "return [c.x - t.x, c.y - t.y, c.z - t.z];"))


def _frames(driver, n=3):
    """Waits for ``n`` more frames of the page's follow loop (each frame
    renders the scene and moves the camera)."""
    start = _follow(driver)["frame"]
    _wait(lambda: _follow(driver)["frame"] >= start + n, 30, f"{n} frames")


def _seek(driver, t):
    driver.execute_script("viewer.animator.pause(); viewer.animator.seek(arguments[0]);", t)
    _frames(driver)


@pytest.fixture(scope="module")
def replay_html(tmp_path_factory):
    """A short push replay (1 s simulated, the push at 0.4 s)."""
    from runner_drake.config import Scenario, with_overrides
    from runner_drake.visual import simulate_with_replay
    s = with_overrides(Scenario(), **{"push.enabled": True, "push.start": 0.4,
                                      "simulation.sim_time": 1.0})
    html = tmp_path_factory.mktemp("replay") / "replay.html"
    result = simulate_with_replay(s, html)
    return html, result


def _drawn_and_empty(driver, html):
    """Opens the replay ``html`` at its start: (a screenshot, the same view
    without the robot: the scene's own colours), the robot shown again."""
    driver.get(html.as_uri())
    _wait(lambda: driver.execute_script(
        "return typeof viewer !== 'undefined' && viewer.animator.duration > 0"), 60,
        "the recording to load")
    _wait(lambda: _follow(driver), 30, "the camera follow loop")
    _seek(driver, 0.0)
    drawn = _screenshot(driver)
    shown = ("viewer.scene_tree.find(['drake', 'visualizer']).set_property('visible', {});"
             "viewer.set_dirty();")
    driver.execute_script(shown.format("false"))
    _frames(driver)
    empty = _screenshot(driver)
    driver.execute_script(shown.format("true"))
    return drawn, empty


def test_replay_draws_the_robot_and_the_camera_follows_it(browser, replay_html):
    html, result = replay_html
    driver = browser
    drawn, empty = _drawn_and_empty(driver, html)
    assert drawn.std() > 10, "the screenshot is blank"
    assert _robot_pixels(drawn) > 2000, _robot_pixels(drawn)
    assert _robot_pixels(empty) < 50, _robot_pixels(empty)
    assert np.abs(drawn - empty).sum(axis=2).astype(bool).sum() > 5000

    # The camera looks from behind (-x in the world, -x in three.js too) and
    # above, at the torso.
    offset = _camera_offset(driver)
    assert offset[0] < -1.0 and offset[1] > 0.2 and abs(offset[2]) < 1e-6, offset
    start = np.array(_follow(driver)["torso"])

    # The user turns the camera (a drag on the canvas) ...
    from selenium.webdriver.common.action_chains import ActionChains
    canvas = driver.find_element("css selector", "#meshcat-pane canvas")
    ActionChains(driver).move_to_element(canvas).click_and_hold().move_by_offset(
        120, 0).release().perform()
    _frames(driver)
    turned = _camera_offset(driver)
    assert np.linalg.norm(turned - offset) > 0.2, (turned, offset)

    # ... and at the end of the replay the camera has followed the torso,
    # keeping the user's turn.
    _seek(driver, float(result.summary["sim_time"]))
    follow = _follow(driver)
    end = np.array(follow["torso"])
    target = np.array(follow["target"])
    t, x = result.logs["plant_state"]
    iq = result.built.plant.GetBodyByName("torso").floating_positions_start()
    p_end = x[iq + 4:iq + 7, -1]                      # world (m); three.js: (x, z, -y)
    assert end[0] == pytest.approx(p_end[0], abs=0.02)
    assert end[2] == pytest.approx(-p_end[1], abs=0.02)
    assert np.hypot(*(end - start)[[0, 2]]) > 0.05    # the robot moved (pushed, trotting)
    assert target[[0, 2]] == pytest.approx(end[[0, 2]], abs=1e-3)
    assert _camera_offset(driver) == pytest.approx(turned, abs=1e-3)
    assert not _severe_errors(driver)


def test_a_go1_replay_draws_its_meshes(browser, tmp_path):
    """The Go1 is drawn with its package's meshes (simplified OBJ files):
    the canvas with the robot differs from the same view without it over
    more than a few thousand pixels, and the page logs no error."""
    from runner_drake.config import Scenario, with_overrides
    from runner_drake.visual import simulate_with_replay
    s = with_overrides(Scenario(), **{"robot.model": "go1", "simulation.sim_time": 0.3})
    html = tmp_path / "go1.html"
    simulate_with_replay(s, html)
    assert html.stat().st_size < 10e6                 # simplified meshes, not 60 MB
    drawn, empty = _drawn_and_empty(browser, html)
    assert np.abs(drawn - empty).sum(axis=2).astype(bool).sum() > 3000
    assert not _severe_errors(browser)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("localhost", 0))
        return s.getsockname()[1]


class _Lines:
    """The lines a subprocess prints, read by a thread; ``wait(pattern)``
    returns the first match (a regex) from the lines not yet consumed."""

    def __init__(self, stream):
        self.queue = queue.Queue()
        self.seen = []
        threading.Thread(target=self._read, args=(stream,), daemon=True).start()

    def _read(self, stream):
        for line in stream:
            self.queue.put(line.rstrip("\n"))
        self.queue.put(None)

    def wait(self, pattern, timeout=90):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            try:
                line = self.queue.get(timeout=max(0.0, deadline - time.monotonic()))
            except queue.Empty:
                break
            if line is None:
                break
            self.seen.append(line)
            match = re.search(pattern, line)
            if match:
                return match
        raise AssertionError(f"no line matching {pattern!r}; the command said:\n"
                             + "\n".join(self.seen))


def _click_control(driver, name):
    """Clicks the button ``name`` in Meshcat's control panel (dat.gui, its
    buttons are list items with the name as text), opening the panel first
    if it is closed."""
    xpath = f"//li[contains(@class, 'function')]/div/span[normalize-space()='{name}']"
    element = _wait(lambda: driver.find_elements("xpath", xpath), 60, f"the {name!r} button")[0]
    if not element.is_displayed():
        # "Open Controls" (clicked in the page: a WebDriver click waits for a
        # frame of the WebGL canvas, seconds under SwiftShader on a loaded machine)
        driver.execute_script("arguments[0].click()", driver.find_element(
            "css selector", ".dg.main > .close-button"))
    element.click()


def test_live_push_right_in_the_browser(browser):
    port = _free_port()
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.Popen(
        [sys.executable, "-m", "runner_drake.cli", "live", "--port", str(port),
         "--sim-time", "60"], cwd=REPO, env=env, stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT, text=True, bufsize=1)
    lines = _Lines(proc.stdout)
    try:
        url = lines.wait(r"live: open (http://\S+)").group(1)
        assert f":{port}" in url
        driver = browser
        driver.get(url)
        _click_control(driver, "Push right")
        push = lines.wait(r"push applied: right, (\S+) N for (\S+) s at t = (\S+) s")
        force, duration, start = map(float, push.groups())
        assert (force, duration) == (220.0, 0.2)      # the sliders' defaults
        ended = lines.wait(r"push ended at t = (\S+) s: the simulation applied (\S+) N s")
        assert float(ended.group(1)) == pytest.approx(start + duration, abs=1e-6)
        assert float(ended.group(2)) == pytest.approx(force * duration, rel=0.01)
        verdict = lines.wait(r"live: (recovered|fell|not recovered) at t = (\S+) s|"
                             r"live: (fell|not recovered)")
        assert verdict.group(1) == "recovered", "\n".join(lines.seen)
        assert float(verdict.group(2)) > start + duration
        errors = _severe_errors(driver)
        assert not errors, [e["message"] for e in errors]
        # The canvas draws the live robot too, the camera behind it and on it
        # (the page renders as it can: on a loaded machine a frame may still
        # show the camera catching up, so the drawn robot is waited for).
        seen = []
        _wait(lambda: seen.append(_robot_pixels(_screenshot(driver))) or seen[-1] > 1000,
              30, "the live robot drawn (orange pixels > 1000)")
        torso, target = driver.execute_script(
            "const p = viewer.scene_tree.find(['drake', 'visualizer', 'runner', 'torso'])"
            ".object.position.clone();"
            "viewer.scene_tree.find(['drake', 'visualizer', 'runner', 'torso'])"
            ".object.getWorldPosition(p);"
            "return [p.toArray(), viewer.controls.target.toArray()];")
        assert np.hypot(torso[0] - target[0], torso[2] - target[2]) < 0.05
        assert torso[0] > 0.3                              # it walked: the camera followed
        assert _camera_offset(driver)[0] < -1.0            # from behind
        _click_control(driver, "Stop")
        rtf = lines.wait(r"live: real-time factor (\S+) \(trotting")
        lines.wait(r"simulation's own work ran at")
        assert float(rtf.group(1)) > 0
        assert proc.wait(timeout=60) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_ci_runs_the_readme_test_command():
    """.ci/run is the README's test command, which installs the browser."""
    readme = (REPO / "README.md").read_text()
    command = next(line for line in readme.splitlines()
                   if "python -m pytest" in line and "pip install" in line)
    assert "chromium chromium-driver" in command
    assert command in (REPO / ".ci" / "run").read_text().splitlines()
