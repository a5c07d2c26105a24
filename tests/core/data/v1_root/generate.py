"""Writes this folder: a root with three passes made by usdretime at commit f7a2884 (record version 1).

Run once, from this folder, with that commit's code (``python generate.py``); the files it wrote are
committed as data so that a later record format is tested against layers written by the earlier one
(tests/core/test_pass_record.py). Rerunning it with newer code would defeat that purpose.

    pass 1  /World/Ball, whole shot                     (muted afterwards)
    pass 2  /World/Ball, --range 8:36 --blend 3, --onto
    pass 3  /World/Lamp.inputs:intensity (an attribute target), --onto

``expected.json`` holds what that code printed and composed: ``passes --json``, the baked values,
and the key times of a fourth ``retime --onto`` on a copy (all compared by the test).
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from pxr import Gf, Sdf, Usd, UsdGeom

from usdretime.sketch import write_sketch
from usdretime.synth import perform, timing_from_keys
from usdretime.timing._partial import keys_in_range, sub_path
from usdretime.passes.retime import project_path
from usdretime.usd.targets import target_motion

KEYS = [0.0, 12.0, 24.0, 36.0, 48.0]
BALL = "/World/Ball"
LAMP = "/World/Lamp.inputs:intensity"
SAMPLE_TIMES = [float(t) for t in np.linspace(-4.0, 56.0, 31)]


def cli(*args: str) -> str:
    r = subprocess.run([sys.executable, "-m", "usdretime.cli", *args], capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"usdretime {' '.join(args)}: {r.stderr}")
    return r.stdout


def shot() -> None:
    stage = Usd.Stage.CreateNew("shot.usda")
    stage.SetTimeCodesPerSecond(24.0)
    stage.SetFramesPerSecond(24.0)
    stage.SetStartTimeCode(0.0)
    stage.SetEndTimeCode(48.0)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    op = UsdGeom.Xform.Define(stage, BALL).AddTranslateOp()
    for t, (x, y) in zip(KEYS, [(0, 4), (2, 0), (4, 3), (6, 0), (8, 2)]):
        op.Set(Gf.Vec3d(x, y, 0), t)
    lamp = UsdGeom.Xform.Define(stage, "/World/Lamp").GetPrim()
    a = lamp.CreateAttribute("inputs:intensity", Sdf.ValueTypeNames.Float)
    for t, v in zip(KEYS, [0.0, 5.0, 1.0, 4.0, 2.0]):
        a.Set(v, t)
    stage.GetRootLayer().Save()


def sketch(stage_file: str, target: str, new: list[float], out: str, seed: int, part: tuple[float, float] | None = None) -> None:
    stage = Usd.Stage.Open(stage_file)
    tm = target_motion(stage, target)
    path = project_path(tm.path, tm.view, 24.0)
    path = sub_path(path, keys_in_range(path.key_times, *part, path.prim)) if part else path
    timing = timing_from_keys(path.key_times, np.array(new))
    sk = perform(path.times, path.positions, timing, tcps=24.0, rate=60.0,
                 seed=seed, wobble=0.005, jitter=0.0005, lead_in=0.2, lead_out=0.2)
    write_sketch(out, sk)


def values(root: str) -> dict[str, list]:
    stage = Usd.Stage.Open(root)
    out = {}
    for attr in (f"{BALL}.xformOp:translate", LAMP):
        a = stage.GetAttributeAtPath(attr)
        out[attr] = [list(a.Get(t)) if hasattr(a.Get(t), "__len__") else float(a.Get(t)) for t in SAMPLE_TIMES]
    return out


def main() -> None:
    shot()
    sketch("shot.usda", BALL, [0.0, 10.0, 22.0, 34.0, 46.0], "ball1.json", 1)
    cli("retime", "shot.usda", "--target", BALL, "--sketch", "ball1.json", "-o", "root.pass-001.usda",
        "--root", "root.usda", "--quiet")
    sketch("root.usda", BALL, [10.0, 18.0, 30.0], "ball2.json", 2, part=(8.0, 36.0))  # the keys inside 8..36, acted out
    cli("retime", "root.usda", "--onto", "--target", BALL, "--sketch", "ball2.json", "--range", "8:36",
        "--blend", "3", "--quiet")
    sketch("root.usda", LAMP, [0.0, 10.0, 26.0, 35.0, 50.0], "lamp.json", 3)
    cli("retime", "root.usda", "--onto", "--target", LAMP, "--sketch", "lamp.json", "--quiet")
    cli("passes", "root.usda", "mute", "1")
    listing = json.loads(cli("passes", "root.usda", "--json"))
    with tempfile.TemporaryDirectory() as tmp:
        cli("bake", "root.usda", "-o", str(Path(tmp) / "baked.usda"), "--quiet")
        baked = Usd.Stage.Open(str(Path(tmp) / "baked.usda"))
        baked.GetRootLayer().subLayerPaths.append(str(Path("shot.usda").resolve()))
        baked_values = {}
        for attr in (f"{BALL}.xformOp:translate", LAMP):
            a = baked.GetAttributeAtPath(attr)
            baked_values[attr] = {str(t): (list(a.Get(t)) if hasattr(a.Get(t), "__len__") else float(a.Get(t))) for t in a.GetTimeSamples()}
        copy = Path(tmp) / "copy"
        shutil.copytree(".", copy, ignore=shutil.ignore_patterns("*.py", "expected.json", ".*"))
        onto = json.loads(cli("retime", str(copy / "root.usda"), "--onto", "--target", BALL, "--sketch",
                              str(copy / "ball1.json"), "--quiet", "--json"))
    doc = {
        "passes": listing["passes"],
        "shot": listing["shot"],
        "composed": values("root.usda"),
        "sample_times": SAMPLE_TIMES,
        "baked": baked_values,
        "onto_new_key_times": onto["new_key_times"],
        "onto_old_key_times": onto["old_key_times"],
    }
    Path("expected.json").write_text(json.dumps(doc, indent=1) + "\n")


if __name__ == "__main__":
    main()
