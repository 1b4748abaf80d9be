"""Meshcat HTML animation: self-contained page, every frame recorded, no network loads."""

import base64
import contextlib
import os
import re
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from helpers.factories import TRALLFA

from design import load_design
from models.animation import animation_html, resample, write_animation
from models.kinematics import tool_position

FRAME_RATE_HZ = 30.0
T_S = np.linspace(0.0, 0.2, 21)  # 0.2 s: frames 0..6 at 30 Hz
Q_RAD = np.column_stack([np.linspace(0.0, 0.5, 21), np.full(21, 0.3), np.linspace(0.2, -0.2, 21)])

#: Absolute URLs that Drake's bundled meshcat/three.js contains but that a normal view never
#: loads: the XHTML namespace, two links in comments, the "WebXR not available" anchor, and
#: the WebXR controller-model CDN (fetched only when a VR session starts with controllers).
INERT_URLS = {
    "http://www.w3.org/1999/xhtml",
    "https://beej.us/blog/data/javascript-gamepad/",
    "https://developer.mozilla.org/en-US/docs/Web/Security/Secure_Contexts",
    "https://immersiveweb.dev/",
    "https://cdn.jsdelivr.net/npm/@webxr-input-profiles/assets@1.0/dist/profiles",
}


@pytest.fixture(scope="module")
def design():
    return load_design(TRALLFA)


@pytest.fixture(scope="module")
def html(design):
    return animation_html(design, T_S, Q_RAD, payload_kg=2.0, frame_rate_Hz=FRAME_RATE_HZ)


def _blobs(html: str) -> list[bytes]:
    """The msgpack commands embedded as base64 data: URLs."""
    found = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html)
    return [base64.b64decode(b) for b in found]


def _animation_frames(blob: bytes) -> set[int]:
    """Frame numbers of the keyframes in a msgpack set_animation command.

    Each keyframe is a map with a "time" key (msgpack fixstr a4) whose value is a
    positive fixint, uint8 (cc) or uint16 (cd).
    """
    frames = set()
    for m in re.findall(rb"\xa4time(\xcd..|\xcc.|[\x00-\x7f])", blob, re.S):
        frames.add(int.from_bytes(m[1:], "big") if len(m) > 1 else m[0])
    return frames


def test_resample_puts_frames_on_the_rate_grid():
    frames, q = resample(T_S, Q_RAD, frame_rate_Hz=FRAME_RATE_HZ)
    np.testing.assert_allclose(frames, np.arange(7) / FRAME_RATE_HZ)
    assert q.shape == (7, 3)
    np.testing.assert_allclose(q[3], [0.25, 0.3, 0.0], atol=1e-12)  # t = 0.1 s, mid-way
    np.testing.assert_allclose(q[-1], Q_RAD[-1])  # 0.2 s lies past frame 5; frame 6 holds it
    # A log not starting at zero plays from frame 0.
    frames2, q2 = resample(T_S + 5.0, Q_RAD, frame_rate_Hz=FRAME_RATE_HZ)
    np.testing.assert_allclose(frames2, frames, atol=1e-12)
    np.testing.assert_allclose(q2, q, atol=1e-12)


@pytest.mark.parametrize(
    ("t", "q", "rate", "match"),
    [
        (T_S, Q_RAD[:, :2], 30.0, "q_rad"),
        (T_S[::-1], Q_RAD, 30.0, "increasing"),
        (T_S, Q_RAD, 0.0, "positive"),
        (np.array([]), np.zeros((0, 3)), 30.0, "q_rad"),
    ],
)
def test_resample_rejects_bad_input(t, q, rate, match):
    with pytest.raises(ValueError, match=match):
        resample(t, q, frame_rate_Hz=rate)


def test_html_is_a_meshcat_page_with_the_arm(html):
    assert html.lstrip().lower().startswith("<!doctype html") or "<html" in html[:500]
    assert "MeshCat.Viewer" in html
    assert len(html) > 1_000_000  # the meshcat/three.js bundle is inline (about 2.2 MB)
    scene = b"".join(_blobs(html))
    for body in ("link1", "link2", "link3", "gripper"):
        assert f"/drake/visualizer/{body}".encode() in scene


def test_every_frame_is_in_the_animation(html):
    animations = [b for b in _blobs(html) if b"set_animation" in b]
    assert len(animations) == 1
    # All 7 frames, none lost to frame-number rounding.
    assert _animation_frames(animations[0]) == set(range(7))


def test_html_needs_no_network(html):
    # Nothing is pulled in by a tag: no script src, stylesheet link, img or iframe.
    assert not re.search(r"<(script|link|img|iframe)[^>]+(src|href)\s*=", html, re.I)
    # Every fetch of a literal reads an inline data: URL.
    for literal in re.findall(r"fetch\(\s*[\"'`]([^\"'`]{0,40})", html):
        assert literal.startswith("data:"), literal
    # No ES module import from the network.
    assert not re.search(r"import\s*\(?\s*[\"'`]https?://", html)
    # The only absolute URLs are the known inert ones (a Drake upgrade adding one fails here).
    urls = set(re.findall(r"https?://[^\s\"'`<>)\\]+", html))
    assert urls <= INERT_URLS, urls - INERT_URLS


def test_write_animation_with_tool_path(design, tmp_path):
    result = SimpleNamespace(
        t_s=T_S,
        q_rad=Q_RAD,
        payload_kg=1.0,
        tool_position_m=tool_position(design, Q_RAD),
    )
    out = write_animation(tmp_path / "anim" / "run.html", design, result, frame_rate_Hz=10.0)
    assert out == Path(tmp_path / "anim" / "run.html")
    text = out.read_text(encoding="utf-8")
    assert out.stat().st_size > 1_000_000
    assert b"/drake/tool_path" in b"".join(_blobs(text))
    animations = [b for b in _blobs(text) if b"set_animation" in b]
    assert _animation_frames(animations[0]) == set(range(3))  # 0.2 s at 10 Hz


def test_bad_tool_path_is_rejected_before_any_work(design):
    with pytest.raises(ValueError, match="tool_path_m"):
        animation_html(design, T_S, Q_RAD, tool_path_m=np.zeros((4, 2)))


@pytest.mark.skipif(not Path("/proc/self/fd").is_dir(), reason="needs /proc")
def test_meshcat_server_is_shut_down(design):
    def sockets():
        count = 0
        for fd in os.listdir("/proc/self/fd"):
            with contextlib.suppress(OSError):  # closed meanwhile
                count += os.readlink(f"/proc/self/fd/{fd}").startswith("socket:")
        return count

    animation_html(design, T_S[:3], Q_RAD[:3])  # warm up any one-off sockets
    before = sockets()
    animation_html(design, T_S[:3], Q_RAD[:3])
    assert sockets() <= before
