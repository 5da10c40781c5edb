"""`footfall view` in a real browser: headless Chromium driven by Playwright draws the robot, moves
the speed slider, pushes the robot, walks a policy trained to turn to a goal clicked on the ground
off its axis over the plan's drawn footprints, shows the turn control as the policy was trained,
refuses a bad plan file, shares the robot between tabs, and Ctrl-C ends the server.

Needs Playwright (the `test` extra) and a Chromium (Debian's `chromium`, or FOOTFALL_CHROMIUM);
without them it skips with the reason. CI installs both.
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request

import numpy as np
import pytest

from footfall.robot.spec import load_robot
from footfall.viewer.server import CAMERA_OFFSET_M, LOOK_AT_HEIGHT

pytestmark = pytest.mark.slow

CHROMIUM = os.environ.get("FOOTFALL_CHROMIUM") or shutil.which("chromium") or shutil.which("chromium-browser")
# software WebGL (no GPU), and none of Chromium's own network traffic
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--no-first-run", "--disable-quic"]
ROBOT_RGB = (235, 130, 40)
CAMERA_FOV_RAD = np.radians(75.0)  # Viser's initial vertical field of view


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def browser():
    playwright = pytest.importorskip("playwright.sync_api", reason="Playwright is not installed (pip install playwright)")
    if CHROMIUM is None:
        pytest.skip("no Chromium found (apt install chromium, or set FOOTFALL_CHROMIUM)")
    with playwright.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield b
        b.close()


def _serve(policy: str, vx: float):
    port = _free_port()
    proc = subprocess.Popen([sys.executable, "-m", "footfall.cli", "view", "--policy", policy, "--port", str(port),
                             "--vx", str(vx)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    line = proc.stdout.readline()  # the URL, once the server listens
    if f"127.0.0.1:{port}" not in line:
        proc.kill()
        pytest.fail(f"footfall view did not start: {line}{proc.stdout.read()}")
    return proc, f"http://127.0.0.1:{port}"


@pytest.fixture(scope="module")
def server():
    proc, url = _serve("ls", 0.2)
    yield proc, url
    if proc.poll() is None:
        proc.kill()


@pytest.fixture
def turning_server():
    """A policy trained to turn (ls_plans), standing: it walks a goal off its axis."""
    proc, url = _serve("ls_plans", 0.0)
    yield proc, url
    proc.kill()
    proc.wait(10)


def _readout(page) -> dict:
    """The page's live readout: its numbers, whether a plan is done, and what was last not applied."""
    text = page.inner_text("body")
    out = {}
    for key, pattern in (("measured_vx", r"measured v_x ([+-][\d.]+)"), ("measured_vy", r"measured .*?v_y ([+-][\d.]+)"),
                         ("commanded_vx", r"commanded v_x ([+-][\d.]+)"), ("pushes", r"pushes (\d+)"),
                         ("falls", r"falls (\d+)"), ("rtf", r"real-time factor ([\d.]+)"), ("t", r"\bt ([\d.]+) s"),
                         ("turn", r"turn ([+-][\d.]+) rad/s"), ("plan_footstep", r"footstep (\d+) of \d+; its end"),
                         ("plan_away", r"its end ([\d.]+) m away")):
        m = re.search(pattern, text)
        if m:
            out[key] = float(m.group(1))
    out["plan_done"] = "done, stepping in place at its end" in text
    refused = re.search(r"not applied: (.*)", text)
    out["refused"] = refused.group(1).strip() if refused else None
    return out


def _until(read, done, timeout_s: float, every_s: float, miss) -> list:
    """read() until done(value) holds: every value read, the last one passing; miss(values) fails."""
    seen, end = [], time.monotonic() + timeout_s
    while True:
        seen.append(read())
        if done(seen[-1]):
            return seen
        if time.monotonic() > end:
            miss(seen)
        time.sleep(every_s)


def _wait_for(page, predicate, timeout_s: float, every_s: float = 0.25) -> list[dict]:
    """Readouts until predicate(readout) holds; all of them (the last one passing) or fails."""
    return _until(lambda: _readout(page), lambda r: bool(r) and predicate(r), timeout_s, every_s,
                  lambda seen: pytest.fail(f"the readout never got there: {seen[-3:]}"))


def _open(browser, url):
    page = browser.new_page(viewport={"width": 1100, "height": 750})
    page.set_default_timeout(60_000)  # a page action waits on software WebGL, slow on two busy cores
    page.goto(url)
    _wait_for(page, lambda r: r.get("t", 0) > 1.0, 90)
    return page


def _canvas_rgb(page) -> np.ndarray:
    """The 3D view as drawn now, (H, W, 3) int. A page screenshot clipped to the canvas: an element
    screenshot first waits for the canvas to hold still over two frames, slow where software WebGL
    shares two busy cores."""
    from io import BytesIO

    import imageio.v2 as imageio

    box = page.locator("canvas").first.bounding_box()
    return imageio.imread(BytesIO(page.screenshot(clip=box)))[..., :3].astype(int)


def _robot_pixels(page) -> int:
    shot = _canvas_rgb(page)
    r, g, b = shot[..., 0], shot[..., 1], shot[..., 2]
    # the robot's orange, lit or in shade: red well above green well above blue
    return int(((r > 90) & (r - g > 40) & (g - b > 25)).sum())


def test_the_page_draws_the_robot_and_its_controls_drive_it(browser, server):
    proc, url = server
    page = _open(browser, url)
    assert _robot_pixels(page) > 300

    slider = page.get_by_role("slider").first  # forward speed, 0.2 m/s now
    assert float(slider.get_attribute("aria-valuenow")) == pytest.approx(0.2)
    _wait_for(page, lambda r: abs(r["measured_vx"] - 0.2) < 0.08, 30)
    slider.focus()
    for _ in range(35):  # 0.01 m/s a key
        page.keyboard.press("ArrowRight")
    assert float(slider.get_attribute("aria-valuenow")) == pytest.approx(0.55)
    _wait_for(page, lambda r: r["commanded_vx"] == pytest.approx(0.55), 5)
    _wait_for(page, lambda r: abs(r["measured_vx"] - 0.55) < 0.08, 30)  # the robot follows

    before = _readout(page)
    page.get_by_role("button", name="Push").click()  # 5 N s to the left (the page's defaults)
    seen = _wait_for(page, lambda r: r["pushes"] == before["pushes"] + 1, 5)
    for _ in range(8):
        time.sleep(0.25)
        seen.append(_readout(page))
    # the push reaches the simulation: over the next steps the robot moves left far faster than it sways
    assert max(r["measured_vy"] for r in seen) > 0.25 or seen[-1]["falls"] > before["falls"]
    t = _readout(page)["t"]
    _wait_for(page, lambda r: r["t"] > t, 5)  # still walking (its real-time factor: footfall view --measure-s)
    if os.environ.get("FOOTFALL_VIEW_SCREENSHOT"):  # the README's picture
        page.screenshot(path=os.environ["FOOTFALL_VIEW_SCREENSHOT"])
    page.close()


def _ground_pixel(page, ahead_m: float, left_m: float = 0.0) -> tuple[float, float]:
    """Where the ground ahead_m in front of the robot and left_m to its left is on the page: the
    camera follows the robot at the server's offset, so the point stays at one pixel while it walks."""
    box = page.locator("canvas").first.bounding_box()
    forward = -CAMERA_OFFSET_M / np.linalg.norm(CAMERA_OFFSET_M)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    ray = np.array([ahead_m, left_m, -LOOK_AT_HEIGHT * load_robot("bruce").nominal_base_height_m]) - CAMERA_OFFSET_M
    focal = box["height"] / 2 / np.tan(CAMERA_FOV_RAD / 2)
    depth = ray @ forward
    return (box["x"] + box["width"] / 2 + focal * (ray @ right) / depth,
            box["y"] + box["height"] / 2 - focal * (ray @ up) / depth)


def _footprint_pixels(page) -> int:
    """Pixels of the 3D view left of the control panel tinted by a see-through footprint: the
    targets' red or blue over the light ground, far paler than the solid targets and touchdowns."""
    panel = page.locator(".mantine-Paper-root").first.bounding_box()
    shot = _canvas_rgb(page)[:, :int(panel["x"])]
    r, g, b = shot[..., 0], shot[..., 1], shot[..., 2]
    pink = (r > 180) & (r - g > 35) & (r - g < 110) & (abs(g - b) < 25)
    pale_blue = (b > 180) & (b - r > 35) & (b - r < 110) & (b - g > 20)
    return int((pink | pale_blue).sum())


def _footprints_until(page, done, timeout_s: float, shot) -> int:
    """Footprint pixels, again until done(count) holds: software WebGL on two busy cores can draw the
    scene seconds after the readout shows it. Fails keeping the page as it was last drawn in shot."""
    def miss(counts):
        page.screenshot(path=shot)
        pytest.fail(f"{counts[-1]} footprint pixels after {timeout_s:.0f} s, {_robot_pixels(page)} of the robot, "
                    f"readout {_readout(page)} (the page as it was drawn: {shot})")
    return _until(lambda: _footprint_pixels(page), done, timeout_s, 0.5, miss)[-1]


def test_a_click_on_the_ground_walks_a_turning_robot_there_over_the_plans_footprints(browser, turning_server,
                                                                                      tmp_path):
    """The click's ray meets the ground 0.7 m ahead and 0.35 m to the left: the plan, drawn as
    footprints, turns to face the spot, walks to it and steps in place on its last footprints, which
    a velocity command then takes away. It walks at a third of real time, so that the page's readout,
    which lags where the browser renders in software, sees it go."""
    proc, url = turning_server
    page = _open(browser, url)
    falls = _readout(page)["falls"]
    turn, _ = _slider(page, "turn rate")  # over the trained range, and the keys step it
    assert (turn.get_attribute("aria-disabled") != "true" and float(turn.get_attribute("aria-valuemin")) == -1.5
            and float(turn.get_attribute("aria-valuemax")) == 1.5)
    for _ in range(3):
        page.keyboard.press("J")  # left, 0.05 rad/s a press
    _wait_for(page, lambda r: r.get("turn") == pytest.approx(0.15), 20)
    for _ in range(3):
        page.keyboard.press("L")
    _wait_for(page, lambda r: r.get("turn") == pytest.approx(0.0, abs=1e-9), 20)
    rtf, rtf_box = _slider(page, "real-time factor")
    rtf_box.fill("0.3")  # one action: every key press is a round trip to a busy browser
    assert float(rtf.get_attribute("aria-valuenow")) == pytest.approx(0.3)
    before = _footprint_pixels(page)  # the targets' tints alone
    page.mouse.click(*_ground_pixel(page, 0.7, 0.35))
    seen = _wait_for(page, lambda r: "plan_away" in r, 30)
    seen += _wait_for(page, lambda r: r["plan_done"] and r["plan_away"] < 0.05, 90)
    # it set off from about as far from the spot as the click was, and got there standing
    assert 0.65 < max(r.get("plan_away", 0.0) for r in seen) < 0.95
    assert _readout(page)["falls"] == falls
    # the camera followed it on its orbit: about 9000 of the robot's pixels there, 1300 on the browser's
    # default 5 m orbit, which a tab's own camera reported while it loaded once set for good
    assert _robot_pixels(page) > 4000
    # The footprints stay until a velocity command; counted with the robot stepping in place, so that
    # the count does not hang on how far a software renderer let it walk (test_viewer.py pins that
    # they are drawn when the plan starts). Eight footprints behind the robot are about 2000 pixels.
    with_prints = _footprints_until(page, lambda n: n > before + 1000, 60, tmp_path / "with_footprints.png")
    forward, _ = _slider(page, "forward speed")
    forward.focus()
    page.keyboard.press("ArrowRight")  # any velocity command ends the plan
    _wait_for(page, lambda r: "plan_away" not in r, 10)
    _footprints_until(page, lambda n: n < with_prints - 1000, 30, tmp_path / "without_footprints.png")
    page.close()


def _slider(page, label: str):
    """The slider with this label: its thumb, and the number box beside it."""
    root = page.locator("label", has_text=label).first.get_attribute("for")
    return (page.locator(f"[id='{root}'] [role=slider]"),
            page.locator(f"xpath=//*[@id='{root}']/following-sibling::div//input"))


def test_the_turn_control_follows_the_trained_range_and_a_bad_plan_file_is_refused(browser, server):
    proc, url = server
    page = _open(browser, url)
    turn = page.locator("[role=slider][aria-disabled=true]")  # the only one: ls was trained without turning
    assert turn.count() == 1 and turn.get_attribute("aria-valuemax") == turn.get_attribute("aria-valuemin") == "0"
    assert page.get_by_text("this policy was trained without turning").is_visible()
    page.keyboard.press("L")  # the turn-right key: disabled with its slider
    page.locator("input[type=file]").set_input_files(files=[{"name": "bad.json", "mimeType": "application/json",
                                                             "buffer": b'{"robot": "bruce"}'}])
    _wait_for(page, lambda r: r["refused"] == "bad.json: no 'step_duration_s'", 60)
    r = _readout(page)
    assert r["turn"] == 0.0 and "plan_footstep" not in r and "plan_away" not in r
    page.close()


def test_two_tabs_share_one_robot_and_closing_them_keeps_the_server(browser, server):
    proc, url = server
    a, b = _open(browser, url), _open(browser, url)
    pause = b.get_by_role("button", name="Pause / run")
    pause.click()  # paused from one tab...
    time.sleep(1.0)
    tb = _readout(b)["t"]
    time.sleep(1.0)
    assert _readout(b)["t"] == tb
    a.bring_to_front()  # ...the other tab's robot stands still at the same time: one simulation, seen twice
    _wait_for(a, lambda r: r["t"] == tb, 10)
    b.bring_to_front()
    pause.click()
    _wait_for(b, lambda r: r["t"] > tb, 10)
    a.close()
    b.close()
    time.sleep(1.0)
    assert proc.poll() is None
    assert urllib.request.urlopen(url, timeout=10).status == 200
    c = _open(browser, url)  # a new tab after all were closed
    assert _readout(c)["t"] > tb
    c.close()


def test_ctrl_c_ends_the_server_cleanly(server):
    proc, url = server
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=20) == 130
    with pytest.raises(OSError):
        urllib.request.urlopen(url, timeout=2)
