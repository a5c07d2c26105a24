"""Hostile files: sketch and USD files are data. Nothing in them is executed or chooses where to
write or what to delete; a root's and a pass's recorded metadata is validated before use."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from support import assert_one_line_error, run_cli


@pytest.fixture
def shot(tmp_path: Path):
    from reliability.common import shot_with_root

    return shot_with_root(tmp_path)


def _edit_record(path: Path, fn) -> None:
    from pxr import Sdf

    from usdretime.usd.record import RECORD_KEY, from_vt, to_vt

    layer = Sdf.Layer.OpenAsAnonymous(str(path))
    rec = from_vt(layer.customLayerData[RECORD_KEY])
    fn(rec)
    data = dict(layer.customLayerData)
    data[RECORD_KEY] = to_vt(rec)
    layer.customLayerData = data
    layer.Export(str(path))


def test_remove_delete_never_deletes_a_file_the_record_points_at(shot, tmp_path: Path) -> None:
    root, _, _ = shot
    victim = tmp_path / "elsewhere" / "precious.usda"
    victim.parent.mkdir()
    victim.write_text("#usda 1.0\n")
    _edit_record(root, lambda r: r["passes"].append({"number": 2, "file": str(victim), "muted": True}) or r.update(next=3))
    r = run_cli("passes", root, "remove", "2", "--delete")
    assert_one_line_error(r, 1, "was not deleted")
    assert victim.exists()


@pytest.mark.parametrize(
    "damage, needle",
    [
        (lambda r: r["passes"][0].update(muted="false"), "'muted'"),
        (lambda r: r.update(next=-5), "'next'"),
        (lambda r: r.update(next="9; rm -rf /"), "'next'"),
        (lambda r: r["passes"][0].update(number=True), "pass number"),
        (lambda r: r["passes"][0].update(file="../../etc/passwd"), "not a usd layer path"),
        (lambda r: r["passes"].append(dict(r["passes"][0])), "twice"),
        (lambda r: r.update(passes="all of them"), "'passes'"),
        (lambda r: r.update(range=["0", "inf"]), "'range'"),
    ],
    ids=["muted-string", "next-negative", "next-text", "number-bool", "file-not-usd", "duplicate", "passes-text", "range-text"],
)
@pytest.mark.slow
def test_a_damaged_root_record_is_refused_in_one_line(shot, damage, needle) -> None:
    from reliability.common import files_state

    root, sketch, info = shot
    _edit_record(root, damage)
    before = files_state(root.parent)
    for argv in (["passes", root], ["passes", root, "mute", "1"], ["retime", root, "--onto", "--target", info.target, "--sketch", sketch]):
        r = run_cli(*argv)
        assert_one_line_error(r, 1, "record is damaged", needle)
    assert files_state(root.parent) == before


@pytest.mark.slow
def test_a_pass_record_with_escapes_and_wrong_types_lists_safely(shot) -> None:
    root, _, _ = shot

    def damage(r):
        r["target"] = "/World/Ball\x1b[2J\x1b]0;pwned\x07"
        r["group"] = ["/World\x1b[31m", 3]
        r["keys"] = "many"
        r["range"] = {"old": "abc", "new": [1, 1e999]}
        r["view"] = {"matrix": "x", "exec": "rm"}
        r["created"] = 12

    _edit_record(root.parent / "root.pass-001.usda", damage)
    for argv in (["passes", root], ["passes", root, "--json"]):
        r = run_cli(*argv)
        assert r.code == 0, r.err
        assert "\x1b" not in r.out and "\x07" not in r.out
    doc = json.loads(run_cli("passes", root, "--json").out)
    assert doc["passes"][0]["group"] == ["?"]


def test_sketch_and_shot_contents_are_never_executed(shot, tmp_path: Path) -> None:
    """Strings that would run code if anything evaluated them, and paths that would write elsewhere."""
    root, sketch, info = shot
    doc = json.loads(sketch.read_text())
    doc["view"] = "__import__('os').system('touch PWNED')"
    doc["info"] = {"device": "$(touch PWNED2)", "output": "/tmp/usdretime-pwned.usda", "__class__": "os.system"}
    evil = tmp_path / "evil.json"
    evil.write_text(json.dumps(doc))
    before = set(p.name for p in tmp_path.iterdir())
    r = run_cli("retime", info.file, "--target", info.target, "--sketch", evil, "-o", tmp_path / "o.usda", cwd=tmp_path)
    assert r.code in (0, 1, 2)
    assert "Traceback" not in r.err
    after = set(p.name for p in tmp_path.iterdir())
    assert not (after - before - {"o.usda", "ball.retimed.usda", ".ball.retimed.usda.lock"}), after - before
    assert not Path("/tmp/usdretime-pwned.usda").exists()
    assert not list(tmp_path.glob("PWNED*"))


def test_a_shot_that_pretends_to_be_a_root_writes_only_beside_itself(tmp_path: Path, shot) -> None:
    """A user file carrying a fake stack record aimed at another folder: the new pass goes beside the
    root named on the command line, never where the record points."""
    root, sketch, info = shot
    other = tmp_path / "other"
    other.mkdir()
    _edit_record(root, lambda r: r["passes"][0].update(file="./other/../root.pass-001.usda") or r.update(next=7))
    r = run_cli("retime", root, "--onto", "--target", info.target, "--sketch", sketch)
    assert r.code == 0, r.err
    assert (root.parent / "root.pass-007.usda").exists()
    assert list(other.iterdir()) == []


# ------------------------------------------------------------ a FIFO, device or folder is never opened

HANG = 60  # seconds: a command that opened a FIFO would block forever; this bounds the test, not the speed


def _odd(path: Path, kind: str) -> None:
    import os

    if path.exists() or path.is_symlink():
        path.unlink()
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "device":
        path.symlink_to("/dev/zero")
    else:
        path.mkdir()


@pytest.mark.parametrize("kind", ["fifo", "device", "dir"])
def test_a_sublayer_that_is_not_a_file_is_refused_unopened(shot, tmp_path: Path, kind) -> None:
    from reliability.common import hashes

    root, sketch, info = shot
    _odd(tmp_path / "odd.usda", kind)
    (tmp_path / "over.usda").write_text(f"#usda 1.0\n(\n    subLayers = [@./odd.usda@, @./{Path(info.file).name}@]\n)\n")
    before = hashes(tmp_path)
    r = run_cli("retime", tmp_path / "over.usda", "--target", info.target, "--sketch", sketch, "-o", tmp_path / "o.usda", timeout=HANG)
    assert_one_line_error(r, 1, "odd.usda", "not a regular file")
    assert hashes(tmp_path) == before


@pytest.mark.parametrize("kind", ["fifo", "device", "dir"])
def test_a_value_clip_that_is_not_a_file_is_refused_unopened(shot, tmp_path: Path, kind) -> None:
    """Clips are no composition arc: USD opens them only when a value is read, where a FIFO hung the read."""
    from reliability.common import hashes

    root, sketch, info = shot
    _odd(tmp_path / "clip.usda", kind)
    over = (f"#usda 1.0\n(\n    subLayers = [@./{Path(info.file).name}@]\n)\n"
            f'over "{info.target.strip("/").split("/")[0]}"\n{{\n'
            + "".join(f'    over "{name}"\n    {{\n' for name in info.target.strip("/").split("/")[1:-1])
            + f'    over "{info.target.rsplit("/", 1)[1]}" (\n        clips = {{\n            dictionary default = {{\n'
            '                asset[] assetPaths = [@./clip.usda@]\n                string primPath = "/Clip"\n'
            '                double2[] active = [(1, 0)]\n                double2[] times = [(1, 1), (48, 48)]\n'
            "            }\n        }\n    )\n    {\n    }\n"
            + "".join("    }\n" for _ in info.target.strip("/").split("/")[1:-1]) + "}\n")
    (tmp_path / "over.usda").write_text(over)
    before = hashes(tmp_path)
    for argv in (["peaks", tmp_path / "over.usda", "--target", info.target],
                 ["retime", tmp_path / "over.usda", "--target", info.target, "--sketch", sketch, "-o", tmp_path / "o.usda"]):
        assert_one_line_error(run_cli(*argv, timeout=HANG), 1, "clip.usda", "not a regular file")
    assert hashes(tmp_path) == before


@pytest.mark.parametrize("kind", ["fifo", "device", "dir"])
def test_a_pass_that_is_not_a_file_is_listed_and_refused_unopened(shot, kind) -> None:
    root, sketch, info = shot
    _odd(root.parent / "root.pass-001.usda", kind)
    r = run_cli("passes", root, timeout=HANG)
    assert r.code == 0, r.err
    assert "not a regular file" in r.out
    r = run_cli("passes", root, "--json", timeout=HANG)
    assert json.loads(r.out)["passes"][0]["problem"].startswith("not a regular file")
    r = run_cli("passes", root, "mute", "1", timeout=HANG)
    assert r.code == 0, r.err
    r = run_cli("retime", root, "--onto", "--target", info.target, "--sketch", sketch, timeout=HANG)
    assert r.code == 0 or "not a regular file" in r.err, r.err  # muted now: the stage no longer names it
    assert "Traceback" not in r.err


@pytest.mark.parametrize("kind", ["fifo", "device", "dir"])
def test_a_root_or_sketch_that_is_not_a_file_is_refused_unopened(shot, tmp_path: Path, kind) -> None:
    root, sketch, info = shot
    _odd(tmp_path / "odd.usda", kind)
    assert_one_line_error(run_cli("passes", tmp_path / "odd.usda", timeout=HANG), 1, "odd.usda")
    _odd(tmp_path / "odd.json", kind)
    r = run_cli("retime", info.file, "--target", info.target, "--sketch", tmp_path / "odd.json", "-o", tmp_path / "o.usda", timeout=HANG)
    assert_one_line_error(r, 1, "odd.json", "not a file")


def test_a_crate_with_a_prim_spec_usd_cannot_read_is_one_line_not_an_abort(shot, tmp_path: Path) -> None:
    """One byte of the ball's usdc changed makes a prim spec USD cannot hand out; USD's own asset listing
    (GetCompositionAssetDependencies, UsdUtils) then aborted the process (SIGABRT, exit 134) before any
    line was said. Found by the usdc fuzz at 1,000 cases."""
    from pxr import Sdf

    from reliability.common import hashes

    root, sketch, info = shot
    crate = tmp_path / "damaged.usdc"
    Sdf.Layer.FindOrOpen(str(info.file)).Export(str(crate))
    b = bytearray(crate.read_bytes())
    b[97] = 215
    crate.write_bytes(bytes(b))
    before = hashes(tmp_path)
    for argv in (["peaks", crate, "--target", info.target],
                 ["retime", crate, "--target", info.target, "--sketch", sketch, "-o", tmp_path / "o.usda"]):
        assert_one_line_error(run_cli(*argv, timeout=HANG), 1, "damaged.usdc", "damaged")
    assert hashes(tmp_path) == before


# ------------------------------------------------------------ no display


@pytest.mark.parametrize("command", [["record", "--device", "mouse", "-o", "s.json"], ["view", "ball"]])
def test_without_a_display_mouse_record_and_view_say_so_in_one_line(command: list[str], tmp_path: Path) -> None:
    run = run_cli(*command, cwd=tmp_path, env={"DISPLAY": "", "WAYLAND_DISPLAY": ""})
    assert_one_line_error(run, 1, "cannot open a window", "display")  # GLFW's reason, no pyGLFW warning beside it
    assert not (tmp_path / "s.json").exists()


# ------------------------------------------------------------ a command that succeeded says so


@pytest.mark.parametrize("stdout", ["closed", "full"])
def test_a_finished_write_exits_0_when_stdout_is_closed_or_full(shot, tmp_path: Path, stdout) -> None:
    """`retime ... >&-` and `> /dev/full`: the pass and root are written whole, exit 0, at most one line
    on stderr saying the files are whole; nothing printed lands in a file the command opened."""
    import os
    import subprocess
    import sys

    root, sketch, info = shot
    out = open(os.devnull if stdout == "closed" else "/dev/full", "w")
    argv = [sys.executable, "-m", "usdretime.cli", "retime", info.file, "--target", info.target, "--sketch", str(sketch),
            "-o", str(tmp_path / "n.pass.usda"), "--root", str(tmp_path / "n.usda")]
    if stdout == "closed":
        p = subprocess.run(argv, stderr=subprocess.PIPE, text=True, timeout=120, close_fds=True, stdout=None,
                           preexec_fn=lambda: os.close(1))
    else:
        p = subprocess.run(argv, stdout=out, stderr=subprocess.PIPE, text=True, timeout=120)
    out.close()
    assert p.returncode == 0, p.stderr
    lines = [line for line in p.stderr.splitlines() if line.strip()]
    assert len(lines) <= 1 and "Traceback" not in p.stderr, p.stderr
    if stdout == "full":
        assert "whole" in lines[0]
    from usdretime.passes import stack

    assert [e.number for e in stack.load(tmp_path / "n.usda").passes] == [1]
    for f in tmp_path.glob(".n*"):  # the lock beside the root would have taken fd 1 and the report with it
        assert b"pass:" not in f.read_bytes() and b"root:" not in f.read_bytes(), f


@pytest.mark.parametrize(
    "arg, needle, code",
    [
        ("a" * 300 + ".usda", "file name too long", 1),
        ("nl\nx.usda", "newline", 2),
    ],
    ids=["300-char-shot", "newline-shot"],
)
def test_a_hostile_shot_name_is_one_line(shot, arg, needle, code) -> None:
    root, sketch, info = shot
    r = run_cli("retime", arg, "--target", info.target, "--sketch", sketch, "-o", root.parent / "o.usda")
    assert r.code in (1, 2) and "Traceback" not in r.err, r.err
    assert len([line for line in r.err.splitlines() if line.strip()]) == 1, r.err


@pytest.mark.parametrize(
    "out, needle, code",
    [
        ("a" * 300 + ".usda", "longer than", 2),
        ("nl\nx.usda", "newline", 2),
        (b"x\xff.usda", "not valid utf-8", 2),
    ],
    ids=["300-char", "newline", "not-utf8"],
)
def test_a_hostile_output_name_is_refused_in_one_line_and_nothing_is_written(shot, out, needle, code) -> None:
    import os

    from reliability.common import hashes

    root, sketch, info = shot
    before = hashes(root.parent)
    name = os.fsdecode(out) if isinstance(out, bytes) else out
    r = run_cli("retime", info.file, "--target", info.target, "--sketch", sketch, "-o", os.path.join(root.parent, name))
    assert_one_line_error(r, code, needle)
    assert hashes(root.parent) == before


def test_a_prim_path_that_is_not_utf8_is_one_line(shot) -> None:
    import os

    root, sketch, info = shot
    r = run_cli("retime", info.file, "--target", os.fsdecode(b"/World/\xff"), "--sketch", sketch, "-o", root.parent / "o.usda")
    assert_one_line_error(r, 2, "not valid utf-8")


def test_a_50000_deep_view_is_one_short_line(shot) -> None:
    root, sketch, info = shot
    r = run_cli("retime", info.file, "--target", info.target, "--sketch", sketch, "-o", root.parent / "o.usda",
                "--view", "[" * 50000 + "]" * 50000)
    assert r.code in (1, 2) and "Traceback" not in r.err, r.err
    assert len(r.err) < 600, len(r.err)


def test_an_unknown_pass_number_is_named_in_one_short_line(shot) -> None:
    root, _, _ = shot
    r = run_cli("passes", root, "mute", "99999")
    assert_one_line_error(r, 1, "no pass 99999", "passes: 1")
    assert len(r.err) < 300


def test_passes_lists_only_the_strongest_later_pass_hiding_each_group(shot) -> None:
    """Three passes on the ball's group: pass 3 hides 1 and 2; pass 2 hides nothing that shows (3 wins
    there), so the listing grows with the passes, not with their pairs."""
    root, sketch, info = shot
    for _ in range(2):
        r = run_cli("retime", root, "--onto", "--target", info.target, "--sketch", sketch)
        assert r.code == 0, r.err
    ps = {p["number"]: p for p in json.loads(run_cli("passes", root, "--json").out)["passes"]}
    assert [s["pass"] for s in ps[3]["shadows"]] == [1, 2]
    assert ps[2]["shadows"] == [] and ps[1]["shadows"] == []
    assert ps[1]["shadowed_by"] == [3] and ps[2]["shadowed_by"] == [3] and ps[3]["shadowed_by"] == []
