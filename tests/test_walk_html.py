"""walk.html as a person sees it: a real (headless) Chromium plays the recorded walk.

A 2 s walk of the default scenario (the golden walk) is written by
``vls-walk``; Chromium opens its walk.html, and at the start, the middle and
the end of the animation the test takes a screenshot, hides the robot (or the
target, or the DRM ellipsoids) and takes another: the pixels that differ are
that object's pixels on the screen. Skipped, with the reason, where no
Chromium can be had (.ci/run installs Debian's ``chromium``).
"""

import json
import subprocess
import sys

import numpy as np
import pytest

from diagrams.walk_view import (
    DRM_ELLIPSOIDS_PATH, ROBOT_PATH, TARGET_PATH, WalkViewParams,
    add_camera_track, camera_track)
from golden_walks import array_digest, drake_version, load_references
from headless_chromium import HeadlessPage, find_chromium

WALK_S = 2.0
WIDTH, HEIGHT = 1280, 720


def test_camera_track_is_the_smoothed_pelvis():
    params = WalkViewParams(smoothing_s=0.6, look_ahead_m=0.4)
    t = np.arange(0.0, 3.0 + 1e-9, 0.003)
    # A centred moving average leaves a straight line as it is ...
    np.testing.assert_allclose(camera_track(t, 0.6 * t, params), 0.6 * t + 0.4, atol=1e-12)
    # ... and removes a step-period wobble (period = the window) in the middle.
    wobble = 0.6 * t + 0.05 * np.sin(2 * np.pi * t / 0.6)
    track = camera_track(t, wobble, params)
    middle = (t > 0.3) & (t < 2.7)
    assert np.abs(track[middle] - (0.6 * t[middle] + 0.4)).max() < 2e-3
    # At both ends the window shrinks to the pelvis itself.
    assert track[0] == pytest.approx(wobble[0] + 0.4)
    assert track[-1] == pytest.approx(wobble[-1] + 0.4)


def test_camera_track_has_one_key_per_recorded_frame():
    from pydrake.geometry import MeshcatAnimation

    animation = MeshcatAnimation(frames_per_second=30.0)
    t = np.linspace(0.0, 2.0, 667)
    assert add_camera_track(animation, t, 0.5 * t) == animation.frame(2.0) + 1 == 61


@pytest.fixture(scope="module")
def walk(tmp_path_factory):
    out = tmp_path_factory.mktemp("walk_html") / "walk"
    result = subprocess.run(
        [sys.executable, "-m", "diagrams.walk_cli", "--scenario", "default", "--duration",
         str(WALK_S), "--out", str(out), "--quiet"], capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr
    return out


def test_recording_for_the_page_does_not_change_the_walk(walk):
    # The walk with Meshcat recording is the golden 2 s default walk, bit for bit.
    references = load_references().get(drake_version())
    if not references or "default" not in references:
        pytest.skip(f"no golden reference for Drake {drake_version()}")
    data = np.load(walk / "walk.npz")
    expected = references["default"]
    assert len(data["t"]) == expected["samples"]
    assert array_digest(data["t"], data["state"].T) == expected["sha256"]["state"]


def _pixels(png: bytes) -> np.ndarray:
    import io

    import matplotlib.image

    return matplotlib.image.imread(io.BytesIO(png), format="png")[..., :3]


def _changed(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Mask of the pixels that differ between two screenshots."""
    return np.abs(a - b).sum(axis=2) > 0.08


def _set_visible(page, path: str, visible: bool):
    parts = [p for p in path.split("/") if p]
    page.evaluate(f"viewer.scene_tree.find({json.dumps(parts)}).set_property('visible', "
                  f"{'true' if visible else 'false'})")


@pytest.fixture(scope="module")
def browser_shots(walk):
    """Screenshots at the start, middle and end: {name: {"time", "shot", "no_robot", ...}}."""
    chromium = find_chromium()
    if chromium is None:
        pytest.skip("no Chromium on this machine (Debian: apt-get install chromium; .ci/run does)")
    shots = {}
    with HeadlessPage(chromium, width=WIDTH, height=HEIGHT) as page:
        # Opened with a time in the link: the page waits there, paused.
        page.open((walk / "walk.html").resolve().as_uri() + "#t=1.25")
        page.evaluate("walkView.ready.then(() => new Promise(r => setTimeout(r, 500)))")
        linked = {"playing": page.evaluate("viewer.animator.playing"),
                  "time": page.evaluate("viewer.animator.time")}
        duration = page.evaluate("walkView.duration")
        legend = page.evaluate("document.getElementById('walk-view-legend').innerText")
        for name, t in (("start", 0.0), ("middle", duration / 2), ("end", duration)):
            page.evaluate(f"walkView.seek({t})")
            png = page.screenshot()
            record = {"time": t, "png": png, "shot": _pixels(png),
                      "camera_x": page.evaluate("viewer.camera.position.x"),
                      "time_label": page.evaluate(
                          "document.getElementById('walk-view-time').textContent")}
            for key, path in (("no_robot", ROBOT_PATH), ("no_target", TARGET_PATH),
                              ("no_ellipsoids", DRM_ELLIPSOIDS_PATH)):
                _set_visible(page, path, False)
                page.evaluate(f"walkView.seek({t})")
                record[key] = _pixels(page.screenshot())
                _set_visible(page, path, True)
            shots[name] = record
    return {"duration": duration, "legend": legend, "shots": shots, "linked": linked}


def test_the_animation_is_the_whole_walk(browser_shots):
    # The recording runs to the end of the walk (one 30 fps frame of rounding).
    assert browser_shots["duration"] == pytest.approx(WALK_S, abs=1 / 30 + 1e-9)
    assert browser_shots["shots"]["end"]["time_label"] == f"t = {browser_shots['duration']:.2f} s"
    # walk.html#t=1.25 opens paused at 1.25 s.
    assert browser_shots["linked"] == {"playing": False, "time": pytest.approx(1.25)}


@pytest.mark.parametrize("name", ["start", "middle", "end"])
def test_the_whole_robot_is_in_frame(browser_shots, name, tmp_path):
    record = browser_shots["shots"][name]
    (tmp_path / f"{name}.png").write_bytes(record["png"])  # for a person to look at
    robot = _changed(record["shot"], record["no_robot"])
    ys, xs = np.nonzero(robot)
    assert robot.sum() > 3000, f"{name}: only {robot.sum()} robot pixels"
    # Whole body: its pixels do not reach the image border, and it is big
    # enough to read (a 1.7 m robot at least a quarter of the height).
    margin = 5
    assert xs.min() > margin and xs.max() < WIDTH - margin, (name, xs.min(), xs.max())
    assert ys.min() > margin and ys.max() < HEIGHT - margin, (name, ys.min(), ys.max())
    assert ys.max() - ys.min() > HEIGHT / 4
    # Followed: the robot stays near the middle of the picture.
    assert abs(0.5 * (xs.min() + xs.max()) - WIDTH / 2) < WIDTH / 4


def test_the_camera_moves_with_the_walker(browser_shots, walk):
    # The camera moved forward (three.js x = world x) as far as the smoothed pelvis did,
    # between the first and the last recorded 30 fps frame (the log ends at 1.998 s, the
    # recording at its frame 59, 1.967 s): the track's keys there, as add_camera_track
    # writes them (float32 in the page).
    from pydrake.geometry import MeshcatAnimation

    data = np.load(walk / "walk.npz")
    t = data["t"]
    track = camera_track(t, data["waist_W"][:, 0])
    animation = MeshcatAnimation(frames_per_second=30.0)
    frames = np.array([animation.frame(float(t[0])), animation.frame(float(t[-1]))])
    keys = np.interp(np.clip(frames / 30.0, t[0], t[-1]), t, track)
    shots = browser_shots["shots"]
    moved = shots["end"]["camera_x"] - shots["start"]["camera_x"]
    assert moved == pytest.approx(keys[1] - keys[0], abs=1e-5)
    assert moved > 0.5


def test_the_target_and_the_ellipsoids_are_visible(browser_shots):
    shots = browser_shots["shots"]
    for name in ("start", "end"):
        target = _changed(shots[name]["shot"], shots[name]["no_target"])
        assert target.sum() > 30, f"{name}: the target cube covers {target.sum()} pixels"
    for name in ("middle", "end"):
        ellipsoids = _changed(shots[name]["shot"], shots[name]["no_ellipsoids"])
        assert ellipsoids.sum() > 300, f"{name}: the DRM ellipsoids cover {ellipsoids.sum()} pixels"
    # The page says what the ellipsoids' scale is.
    assert "(m/s^2)/(N m) is drawn 1 mm long" in browser_shots["legend"]
    assert "VLS target" in browser_shots["legend"]
