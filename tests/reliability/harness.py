"""Fault harness: SIGKILL a forked writer at random moments, and race two writers on one root.

Run as a program (the tests and ``scripts/reliability.py`` do), it prints one JSON document::

    python tests/reliability/harness.py kill --kills 200 --seed 7
    python tests/reliability/harness.py race --rounds 50

The parent imports pxr and the tool once and forks each writer, so a kill costs milliseconds, not
an interpreter start; the children run the real CLI (``usdretime.cli.main``: lock, compute, journal,
pass write, root write). The parent only reads layers with ``Sdf.Layer.OpenAsAnonymous`` (no
stage, no worker threads: the process must stay safe to fork) and checks the invariants after every
kill: the root parses and names only complete passes whose records carry the right number, every
USD file beside it parses, no committed pass was lost, and — after the next run takes the lock
(it must get it at once: the kernel frees a dead holder's flock) — no temporaries, no journal and no
uncommitted pass are left.
"""

from __future__ import annotations

import argparse
import fcntl
import json
import os
import random
import signal
import sys
import tempfile
import threading
import time
from pathlib import Path

os.environ.setdefault("PXR_WORK_THREAD_LIMIT", "1")  # no worker threads in the forking parent
os.environ.setdefault("TF_ENV_SETTING_ALERTS_ENABLED", "0")  # without USD's banner about it

from pxr import Sdf  # noqa: E402

from usdretime import cli, shots  # noqa: E402
from usdretime.passes import lock
from usdretime.io.atomic import TEMP_RE  # noqa: E402
from usdretime.usd.layers import RECORD_KEY, from_vt  # noqa: E402

# the imports a child needs, done once in the parent
import usdretime.cli.commands  # noqa: E402,F401
import usdretime.cli.passes  # noqa: E402,F401
import usdretime.usd.retime  # noqa: E402,F401
import usdretime.passes.stack  # noqa: E402,F401


class Broken(AssertionError):
    pass


def _fork(fn) -> int:
    if threading.active_count() != 1:
        raise RuntimeError("the harness must not fork with threads running")
    pid = os.fork()
    if pid == 0:
        code = 3
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, 1)
            code = fn()
        except BaseException:
            code = 4
        finally:
            os._exit(code)
    return pid


def _redirect_err(path: Path) -> None:
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    os.dup2(fd, 2)
    sys.stderr = os.fdopen(2, "w", buffering=1)


def _run_cli(argv: list[str]) -> int:
    return int(cli.main(argv))


def make_shot(d: Path) -> tuple[Path, Path, str]:
    """A fresh folder with the ball shot, its sketch and a root with pass 1 (made in a child)."""
    d.mkdir(parents=True, exist_ok=True)

    def build() -> int:
        info, sk = shots.build("ball", d)
        return _run_cli(["retime", str(info.file), "--target", info.target, "--sketch", str(sk),
                         "-o", str(d / "root.pass-001.usda"), "--root", str(d / "root.usda"), "--quiet"])

    pid = _fork(build)
    _, status = os.waitpid(pid, 0)
    if os.waitstatus_to_exitcode(status) != 0:
        raise RuntimeError(f"could not build the shot in {d} (status {status})")
    return d / "root.usda", d / "ball.sketch.json", "/World/Ball"


def _open(path: Path):
    try:
        return Sdf.Layer.OpenAsAnonymous(str(path))
    except Exception:
        return None


def check(root: Path) -> dict:
    """The root on disk and every file beside it, against the invariants; the committed passes."""
    layer = _open(root)
    if layer is None:
        raise Broken(f"{root}: the root does not parse")
    rec = layer.customLayerData.get(RECORD_KEY)
    rec = from_vt(rec) if rec is not None else None
    if not isinstance(rec, dict) or rec.get("kind") != "stack":
        raise Broken(f"{root}: the root lost its stack record")
    passes = rec.get("passes", [])
    numbers = [int(p["number"]) for p in passes]
    if numbers != sorted(set(numbers)):
        raise Broken(f"{root}: pass numbers repeat or are out of order: {numbers}")
    if numbers and int(rec["next"]) <= max(numbers):
        raise Broken(f"{root}: next number {rec['next']} would reuse a pass number ({numbers})")
    live = sorted((p for p in passes if not p.get("muted")), key=lambda p: -int(p["number"]))
    want = [p["file"] for p in live] + ["./ball.usda"]
    if list(layer.subLayerPaths) != want:
        raise Broken(f"{root}: sublayers {list(layer.subLayerPaths)} do not match the record {want}")
    for p in passes:
        f = root.parent / p["file"]
        pl = _open(f)
        if pl is None:
            raise Broken(f"{root}: pass {p['number']} names {f}, which is missing or partial")
        prec = from_vt(pl.customLayerData.get(RECORD_KEY))
        if int(prec["stack"]["number"]) != int(p["number"]):
            raise Broken(f"{f}: records number {prec['stack']['number']}, the root says {p['number']}")
        if not pl.GetAttributeAtPath("/World/Ball.xformOp:translate"):
            raise Broken(f"{f}: the pass holds no samples")
    for n in os.listdir(root.parent):
        if n.endswith(".usda") and not TEMP_RE.match(n) and _open(root.parent / n) is None:
            raise Broken(f"{root.parent / n}: a partial layer")
    return {"numbers": numbers, "files": {p["file"] for p in passes}}


def after_recovery(root: Path) -> None:
    """Take the lock as the next run would (must not be refused) and check nothing is left over."""
    fd = os.open(lock.lock_path(root), os.O_RDWR | os.O_CREAT)
    try:  # the kernel frees a dead holder's flock: it must be free now, not after a wait
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        fcntl.flock(fd, fcntl.LOCK_UN)
    except BlockingIOError:
        raise Broken("the killed writer's lock was not freed") from None
    finally:
        os.close(fd)
    with lock.root_lock(root):  # recovery runs on taking the lock
        pass
    left = [n for n in os.listdir(root.parent) if TEMP_RE.match(n)]
    if left:
        raise Broken(f"temporaries left after recovery: {left}")
    if lock.pending_path(root).exists():
        raise Broken("the journal is left after recovery")
    named = check(root)["files"]
    stray = [n for n in os.listdir(root.parent) if ".pass-" in n and n.endswith(".usda") and f"./{n}" not in named]
    if stray:
        raise Broken(f"uncommitted pass files left after recovery: {stray}")


def state(root: Path, named: set[str]) -> dict:
    """What the kill left behind, before recovery: temporaries, a journal, an uncommitted pass."""
    names = os.listdir(root.parent)
    return {
        "temps": [n for n in names if TEMP_RE.match(n)],
        "pending": lock.pending_path(root).exists(),
        "uncommitted": [n for n in names if ".pass-" in n and n.endswith(".usda") and not TEMP_RE.match(n) and f"./{n}" not in named],
    }


KILL_MOMENTS = ("any time", "at the journal", "inside an export", "after a write")
"""When a kill lands, in turn: a random time; as soon as the journal appears (between pass and root); as soon as
a temporary appears (inside USD's export); a random time after the root was last replaced (a write completed).
The last three wait on the files, not on the clock, so a slow or loaded machine still kills inside the write."""

STATE_WAIT = 60.0
"""Seconds a kill waits for the writer to reach its moment before it is killed wherever it is (not counted)."""


def _kill_moment(moment: str, root: Path, rng: random.Random, max_delay: float) -> int:
    """Wait until ``moment`` (see KILL_MOMENTS); 1 if it was reached, 0 if the wait ran out first."""
    if moment == "any time":
        time.sleep(rng.uniform(0.0, max_delay))
        return 1
    folder, pending = root.parent, lock.pending_path(root)
    ino = os.stat(root).st_ino
    reached = {
        "at the journal": lambda: pending.exists(),
        "inside an export": lambda: any(TEMP_RE.match(n) for n in os.listdir(folder)),
        "after a write": lambda: os.stat(root).st_ino != ino,  # the root is replaced by a rename
    }[moment]
    deadline = time.monotonic() + STATE_WAIT
    while not reached():
        if time.monotonic() > deadline:
            return 0
        time.sleep(0.0005)
    if moment == "after a write":
        time.sleep(rng.uniform(0.0, max_delay))
    return 1


def kill_test(kills: int, seed: int, per_dir: int = 8, max_delay: float = 0.6, base: Path | None = None) -> dict:
    rng = random.Random(seed)
    base = Path(base or tempfile.mkdtemp(prefix="usdretime-kill-"))
    stats = {"kills": 0, "left_temps": 0, "left_journal": 0, "rolled_back": 0,
             "completed_writes": 0, "max_passes": 0, "failures": [], "moments": dict.fromkeys(KILL_MOMENTS, 0)}
    root = sketch = target = None
    seen: set[int] = set()
    prev: list[int] = []
    t_start = time.perf_counter()
    for k in range(kills):
        if k % per_dir == 0:
            root, sketch, target = make_shot(base / f"d{k // per_dir:03d}")
            prev = check(root)["numbers"]
            seen = set(prev)

        def writer(root=root, sketch=sketch, target=target, child_seed=rng.randrange(1 << 30)) -> int:
            r = random.Random(child_seed)
            while True:
                op = r.random()
                if op < 0.8:
                    _run_cli(["retime", str(root), "--onto", "--target", target, "--sketch", str(sketch), "--quiet"])
                else:
                    _run_cli(["passes", str(root), "mute" if op < 0.9 else "unmute", "1"])

        pid = _fork(writer)
        moment = KILL_MOMENTS[k % len(KILL_MOMENTS)]
        stats["moments"][moment] += _kill_moment(moment, root, rng, max_delay)
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
        stats["kills"] += 1
        try:
            now = check(root)
            left = state(root, now["files"])
            lost = [n for n in prev if n not in now["numbers"]]
            if lost:
                raise Broken(f"passes lost after a kill: {lost}")
            new = [n for n in now["numbers"] if n not in prev]
            if any(n in seen for n in new):
                raise Broken(f"a pass number was reused: {new}")
            seen.update(new)
            stats["completed_writes"] += len(new)
            after_recovery(root)
            stats["left_temps"] += bool(left["temps"])
            stats["left_journal"] += bool(left["pending"])
            stats["rolled_back"] += bool(left["uncommitted"])
            prev = now["numbers"]
            stats["max_passes"] = max(stats["max_passes"], len(prev))
        except Broken as e:
            stats["failures"].append(f"kill {k}: {e}")
    stats["seconds"] = round(time.perf_counter() - t_start, 1)
    stats["folder"] = str(base)
    return stats


def race_test(rounds: int, base: Path | None = None) -> dict:
    base = Path(base or tempfile.mkdtemp(prefix="usdretime-race-"))
    root, sketch, target = make_shot(base / "race")
    stats = {"rounds": 0, "one_won": 0, "refusals": [], "failures": []}
    before = check(root)["numbers"]
    t_start = time.perf_counter()
    for k in range(rounds):
        go_r, go_w = os.pipe()
        pids = []
        errs = []
        for j in range(2):
            err = base / f"err-{k}-{j}.txt"
            errs.append(err)

            def writer(err=err) -> int:
                os.close(go_w)
                _redirect_err(err)
                os.read(go_r, 1)  # both start at the same moment
                return _run_cli(["retime", str(root), "--onto", "--target", target, "--sketch", str(sketch), "--quiet"])

            pids.append(_fork(writer))
        os.close(go_r)
        os.write(go_w, b"gg")
        os.close(go_w)
        codes = [os.waitstatus_to_exitcode(os.waitpid(p, 0)[1]) for p in pids]
        stats["rounds"] += 1
        texts = [e.read_text() for e in errs]
        for e in errs:
            e.unlink()
        try:
            if sorted(codes) != [0, 1]:
                raise Broken(f"round {k}: exit codes {codes} (want one 0 and one 1): {texts}")
            loser = texts[codes.index(1)]
            lines = [l for l in loser.splitlines() if l.strip()]
            if len(lines) != 1 or "another usdretime" not in lines[0] or "Traceback" in loser:
                raise Broken(f"round {k}: the refusal is not one clear line: {loser!r}")
            now = check(root)["numbers"]
            if now != before + [max(before) + 1]:
                raise Broken(f"round {k}: passes {now} after {before}: want exactly one more")
            before = now
            stats["one_won"] += 1
            if len(stats["refusals"]) < 1:
                stats["refusals"].append(lines[0])
        except Broken as e:
            stats["failures"].append(str(e))
            before = check(root)["numbers"]
    stats["passes"] = len(before)
    stats["seconds"] = round(time.perf_counter() - t_start, 1)
    return stats


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser()
    sub = ap.add_subparsers(dest="what", required=True)
    k = sub.add_parser("kill")
    k.add_argument("--kills", type=int, default=200)
    k.add_argument("--seed", type=int, default=7)
    k.add_argument("--max-delay", type=float, default=0.6)
    k.add_argument("--dir")
    r = sub.add_parser("race")
    r.add_argument("--rounds", type=int, default=50)
    r.add_argument("--dir")
    a = ap.parse_args(argv)
    if a.what == "kill":
        out = kill_test(a.kills, a.seed, max_delay=a.max_delay, base=Path(a.dir) if a.dir else None)
    else:
        out = race_test(a.rounds, base=Path(a.dir) if a.dir else None)
    print(json.dumps(out))
    return 0 if not out["failures"] else 1


if __name__ == "__main__":
    sys.exit(main())
