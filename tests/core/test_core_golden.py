"""A small golden: a hop shot and its sketch (both in goldens/) give exactly the pass in goldens/.

    hop.usda        /Hop/Ball keyed at 0, 6, 12, 18, 24 (up, down, up, down), 24 tcps
    hop.sketch.json the performer's timing: 0, 4, 13, 19, 30
    hop.pass.usda   what `usdretime retime` writes (creation time and shot path normalized)

Set USDRETIME_UPDATE_GOLDENS=1 to rewrite the expected pass after an intended change.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

from support import run_cli

GOLDENS = Path(__file__).parent / "goldens"


def normalized(text: str) -> str:
    text = re.sub(r'string created = "[^"]*"', 'string created = "<created>"', text)
    return re.sub(r'string shot = "[^"]*"', 'string shot = "<shot>"', text)


def test_hop_shot_and_sketch_give_the_golden_pass(tmp_path: Path) -> None:
    out = tmp_path / "hop.pass.usda"
    r = run_cli("retime", GOLDENS / "hop.usda", "--target", "/Hop/Ball", "--sketch", GOLDENS / "hop.sketch.json",
                "-o", out, "--root", tmp_path / "hop.root.usda")
    assert r.code == 0, r.err
    got = normalized(out.read_text())
    expected_file = GOLDENS / "hop.pass.usda"
    if os.environ.get("USDRETIME_UPDATE_GOLDENS") == "1":
        expected_file.write_text(got)
    assert got == expected_file.read_text()
