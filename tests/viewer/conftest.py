"""Fixtures of the viewer tests: small in-memory stages whose positions are simple enough to project by hand."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from pxr import Gf, Usd, UsdGeom, Vt


def peak_stage(with_cube: bool = True) -> Usd.Stage:
    """/World/Dot keyed (0,0,0)@1 → (1,2,0)@11 → (2,0,0)@21 (one y-max peak at the apex); a red cube at (-0.7,2,0)."""
    stage = Usd.Stage.CreateInMemory()
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    stage.SetTimeCodesPerSecond(24)
    stage.SetStartTimeCode(1)
    stage.SetEndTimeCode(21)
    UsdGeom.Xform.Define(stage, "/World")
    dot = UsdGeom.Xform.Define(stage, "/World/Dot")
    op = dot.AddTranslateOp()
    for t, p in ((1, (0, 0, 0)), (11, (1, 2, 0)), (21, (2, 0, 0))):
        op.Set(Gf.Vec3d(*p), t)
    if with_cube:
        cube = UsdGeom.Cube.Define(stage, "/World/Box")
        cube.CreateSizeAttr(0.4)
        cube.CreateDisplayColorAttr(Vt.Vec3fArray([Gf.Vec3f(0.9, 0.1, 0.1)]))
        cube.AddTranslateOp().Set(Gf.Vec3d(-0.7, 2.0, 0.0))
    return stage


@pytest.fixture
def make_peak_stage():
    """The factory ``peak_stage`` as a fixture (test modules are imported by path, not as a package)."""
    return peak_stage


def zigzag_shot(path: Path) -> Path:
    """/World/Ball zig-zags over 7 keys (0, 8, ..., 48 at 24 fps): a circle acted for it matches, but retime's
    self-check doubts the match (most keys fall on one instant)."""
    stage = Usd.Stage.CreateNew(str(path))
    stage.SetTimeCodesPerSecond(24.0)
    stage.SetStartTimeCode(0.0)
    stage.SetEndTimeCode(48.0)
    op = UsdGeom.Xform.Define(stage, "/World/Ball").AddTranslateOp()
    for i, t in enumerate([0.0, 8, 16, 24, 32, 40, 48]):
        op.Set(Gf.Vec3d(float(i), 3.0 if i % 2 else 0.0, 0.0), float(t))
    stage.Save()
    return path


@pytest.fixture
def make_zigzag_shot():
    """The factory ``zigzag_shot`` as a fixture."""
    return zigzag_shot


WINDOW = (1000, 640)  # the window size the window tests open


class Viewer:
    """A `usdretime view` process and its event log, read as it grows."""

    def __init__(self, args: list[str], log: Path, display: str) -> None:
        self.log = log
        self.seen = 0
        self.events: list[dict] = []
        env = dict(os.environ, DISPLAY=display)
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "usdretime.cli", "view", *args, "--pos", "0,0", "--size", f"{WINDOW[0]}x{WINDOW[1]}",
             "--log", str(log)], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)

    def wait(self, pred, what: str, timeout: float = 60.0) -> dict:
        """The first event from here on for which ``pred`` holds (polling the log file the viewer flushes)."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if self.log.exists():
                text = self.log.read_text()  # read once: a line the viewer is still writing is not yet an event
                lines = text.splitlines()
                complete = lines if text.endswith("\n") else lines[:-1]
                for line in complete[len(self.events):]:
                    self.events.append(json.loads(line))
                for i in range(self.seen, len(self.events)):
                    if pred(self.events[i]):
                        self.seen = i + 1
                        return self.events[i]
            if self.proc.poll() is not None:
                raise AssertionError(f"viewer exited ({self.proc.returncode}) before {what}: {self.proc.stderr.read().decode()[-2000:]}")
            time.sleep(0.02)
        raise AssertionError(f"no {what} from the viewer within {timeout} s")

    def action(self, name: str) -> dict:
        return self.wait(lambda e: e["event"] == "action" and e["name"] == name, f"action {name!r}")

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(5)


@pytest.fixture
def viewer_window():
    """The class ``Viewer`` (a `usdretime view` process and its --log) as a fixture; every one opened is killed after."""
    opened: list[Viewer] = []

    def start(args: list[str], log: Path, display: str) -> Viewer:
        v = Viewer(args, log, display)
        opened.append(v)
        return v

    yield start
    for v in opened:
        v.close()
