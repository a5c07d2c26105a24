#!/usr/bin/env python
"""Re-run the reliability suites with a long budget and write docs/RELIABILITY.md from what they did.

    python scripts/reliability.py                 # the long run: 1000 kills, 200 races, 1000 fuzz cases per suite
    python scripts/reliability.py --quick         # the CI budget (200 kills, 50 races, 60 per fuzz suite)
    python scripts/reliability.py --kills 300 --races 50 --fuzz 500 --out /tmp/R.md

It runs ``pytest tests/reliability`` with the budgets in the environment (see
tests/reliability/conftest.py); each test records its numbers as JSON, and pytest's JUnit XML says
which passed. The table's "lost" column is "nothing" only for a suite whose tests all passed.
Needs root for the full-disk and read-only mounts (they are skipped, and said so, without).
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def run_suites(kills: int, races: int, fuzz: int, work: Path) -> tuple[dict, dict, float, str]:
    out = work / "records"
    xml = work / "junit.xml"
    env = dict(os.environ, USDRETIME_KILLS=str(kills), USDRETIME_RACES=str(races), USDRETIME_FUZZ_EXAMPLES=str(fuzz),
               USDRETIME_RELIABILITY_OUT=str(out))
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "pytest", "tests/reliability", "-q", "-p", "no:cacheprovider", f"--junitxml={xml}"],
                       cwd=REPO, env=env, capture_output=True, text=True)
    seconds = time.perf_counter() - t0
    records = {f.stem: json.loads(f.read_text()) for f in sorted(out.glob("*.json"))} if out.exists() else {}
    outcomes: dict[str, str] = {}
    if xml.exists():
        for case in ET.parse(xml).iter("testcase"):
            name = case.get("name", "")
            state = "passed"
            for child in case:
                if child.tag in ("failure", "error"):
                    state = "FAILED"
                elif child.tag == "skipped":
                    state = "skipped: " + (child.get("message") or "")[:120]
            outcomes[name] = state
    tail = "\n".join(p.stdout.strip().splitlines()[-3:])
    return records, outcomes, seconds, tail


def _status(outcomes: dict[str, str], prefix: str) -> tuple[int, str]:
    hits = {k: v for k, v in outcomes.items() if k.startswith(prefix)}
    if not hits:
        return 0, "not run"
    bad = [k for k, v in hits.items() if v == "FAILED"]
    skipped = [v for v in hits.values() if v.startswith("skipped")]
    if bad:
        return len(hits), f"FAILED ({', '.join(bad)})"
    if skipped and len(skipped) == len(hits):
        return len(hits), skipped[0]
    return len(hits), "nothing"


def table(records: dict, outcomes: dict[str, str]) -> list[tuple[str, str, str, str]]:
    rows: list[tuple[str, str, str, str]] = []
    k = records.get("kill", {})
    n, lost = _status(outcomes, "test_kill_a_writer")
    if k:
        rows.append((
            "SIGKILL of a forked writer at a random moment (`retime --onto`, `passes mute/unmute`)",
            f"{k['kills']} kills",
            f"{k['completed_writes']} passes committed between kills; {k['left_journal']} kills landed between journal and root "
            f"({k['rolled_back']} of them after the pass's rename: rolled back by the next run), {k['left_temps']} left a temporary "
            f"(removed by the next run); the next run always got the lock at once; root never named a missing or partial pass",
            "nothing" if lost == "nothing" and not k["failures"] else f"FAILED: {k['failures'][:3]}",
        ))
    r = records.get("race", {})
    n, lost = _status(outcomes, "test_two_writers")
    if r:
        rows.append((
            "Two `retime --onto` on one root, started at the same instant",
            f"{r['rounds']} rounds",
            f"{r['one_won']} rounds: one won, the other exit 1 with one line (`{r['refusals'][0] if r['refusals'] else ''}`); "
            f"{r['passes']} passes at the end, numbered without gaps",
            "nothing" if lost == "nothing" and not r["failures"] else f"FAILED: {r['failures'][:3]}",
        ))
    n, lost = _status(outcomes, "test_a_held_lock_refuses")
    rows.append(("A held lock (`retime --onto`, `passes mute`, `passes remove`)", f"{n}", "exit 1, one line naming the root and the holder's pid; all files byte-identical", lost))
    n, lost = _status(outcomes, "test_uncommitted_pass")
    n2, lost2 = _status(outcomes, "test_rollback_deletes_only")
    rows.append(("Journal: an uncommitted pass, a hostile journal naming another file", f"{n + n2}",
                 "the uncommitted pass (its size and hash as journalled) is removed, the number is given to the next pass; a file without the journalled pass record is never deleted",
                 lost if lost != "nothing" else lost2))
    f = records.get("fuzz", {}).get("counts", {})
    budget = records.get("fuzz", {}).get("budget", "?")

    def fz(label: str, key: str, prefix: str, did: str) -> None:
        ok, refused = f.get(f"{key}:ok", 0), f.get(f"{key}:refused", 0)
        total = f.get(key, ok + refused)
        what = did if ":" not in did else did
        if ok or refused:
            what = f"{refused} refused with exit 1/2 and one line, nothing written; {ok} retimed. " + did
        rows.append((label, f"{total} (budget {budget})", what, _status(outcomes, prefix)[1]))

    fz("Sketch files: JSON/CSV/raw bytes, truncated, wrong types, NaN/inf, decreasing times, one sample, zero-length, 1e300, nested 100k deep",
       "sketch-reader", "test_sketch_reader", "every one a valid sketch (≥2 samples, strictly increasing finite times) or one SketchError line naming the file")
    fz("Same sketches through `retime` (CLI, in-process, fd 2 captured)", "retime-sketch", "test_retime_on_any_sketch", "")
    fz("USD shots: tcps 0/negative/1e±300/nan, NaN and 1e9–1e300 time samples, NaN/inf values, Scope/Material/typeless targets, bad prim paths, groups with nothing animated, truncated text",
       "retime-usda", "test_retime_on_any_usda", "")
    fz("Truncated and bit-flipped `.usdc`", "retime-usdc", "test_truncated_or_corrupt_usdc", "")
    n, lost = _status(outcomes, "test_named_usd_inputs")
    rows.append(("Missing file, text file named .usda, a folder, wrong suffix", f"{n}", "exit 1, one line naming the file", lost))
    n, lost = _status(outcomes, "test_huge_sketch")
    rows.append(("A sketch file over 256 MB", f"{n}", "refused by size before reading", lost))
    fz("Serial streams: random bytes with valid packets among them, cut at random points", "serial-bytes", "test_parsers_take_any_bytes",
       "never an exception, every sample finite")
    fz("Serial: garbage answers to the model/query request", "serial-answers", "test_garbage_answers", "never an exception")
    n, lost = _status(outcomes, "test_a_device_that_answers_with_garbage")
    rows.append(("`record` from a pty device that answers every query with random bytes (ISDV4, Wacom IV, Summagraphics MM)", f"{n * 3}",
                 "exit 1, one line naming the port; no sketch file", lost))
    for kind, prefix, title in (("full", "test_full_disk", "Full disk (1 MB tmpfs filled to the last byte)"),
                                ("ro", "test_read_only_filesystem", "Read-only filesystem (read-only bind mount)")):
        cases = {k: v for k, v in records.items() if k.startswith(f"mount-{kind}-")}
        n, lost = _status(outcomes, prefix)
        lines = "; ".join(f"{v['case']}: `{v['line'].split(': error: ', 1)[-1]}`" for v in cases.values())
        rows.append((title, f"{len(cases)} commands", lines or "—", lost))
    s = records.get("scale", {})
    n, lost = _status(outcomes, "test_ten_thousand")
    if s:
        rows.append((f"Scale: {s['prims']:,} animated prims, a {s['sketch_samples']:,}-sample sketch", "1",
                     f"retimed {s['attributes']:,} attributes / {s['samples']:,} samples in {s['seconds']} s (whole CLI process), "
                     f"peak RSS {s['peak_rss_mb']} MB (bound {s['limit_mb']} MB)", lost))
    v = records.get("viewer-stroke", {})
    n, lost = _status(outcomes, "test_viewer_stroke")
    if v:
        rows.append((f"Viewer drawing a {v['samples']:,}-sample stroke", "1",
                     f"decimated for display only: {v['rows']:,} vertex rows instead of {v['undecimated_rows']:,}, built in {v['build_ms']} ms; the matched sketch keeps every sample",
                     lost))
    for prefix, title, did in (
        ("test_remove_delete_never_deletes", "Hostile root record pointing `remove --delete` at another file", "refused in one line; the file is not deleted"),
        ("test_a_damaged_root_record", "Damaged root records (muted as text, next negative or text, number true, file not a USD path, duplicates, passes as text, range as text) × list/mute/retime --onto",
         "exit 1, one line 'its usdretime record is damaged (…)'; nothing written"),
        ("test_a_pass_record_with_escapes", "Pass record with terminal escapes and wrong types", "listed (text and JSON) with control characters removed and bad fields shown as '?'"),
        ("test_sketch_and_shot_contents_are_never_executed", "Sketch whose view/info hold code and foreign output paths", "nothing executed; only the named outputs written"),
        ("test_a_shot_that_pretends_to_be_a_root", "A root whose record points passes into another folder", "the new pass goes beside the root named on the command line"),
        # one rule for every file written, identity by the real file, bounded work, honest status
        ("test_force_never_overwrites_a_layer_the_shot_is_made_of", "`--force` naming a layer the shot is made of (sublayer, reference, payload) as `-o` or `--root`",
         "exit 1, one line 'that is one of your own layers'; every file here and outside byte-identical"),
        ("test_onto_and_bake_never_overwrite", "`--onto -o` / `bake -o` naming the shot's sublayer or an earlier pass, with `--force`",
         "exit 1, one line; every file byte-identical"),
        ("test_a_file_is_written_only_under_a_name_that_says_its_kind", "A sketch to `.json`/`.csv` only, a PNG to `.png`, a layer to `.usd*` (`record -o x.usda`, `render -o shot.usda`, `retime -o x.json`)",
         "exit 2 before any work, one line naming the kinds; nothing written"),
        ("test_render_and_record_refuse_an_existing_file", "`render` and `record` onto an existing file without `--force`", "exit 1, one line; the file unchanged"),
        ("test_a_symlink_leading_out_of_the_folder", "An output (`retime -o`, `demo DIR --force`) that is a symlink to a file outside the folder",
         "exit 1, one line naming the link and its target; the outside file unchanged"),
        ("test_a_symlink_inside_the_folder", "An output that is a symlink inside the folder", "written whole at its target; the link stays a link"),
        ("test_an_output_that_is_not_a_regular_file", "An output that is a FIFO or a folder", "exit 1, one line; nothing opened or written"),
        ("test_onto_through_a_symlink", "`retime --onto` through a symlink while the real root is locked", "refused in one line (one lock per real file); after, the pass lands beside the real root and the link stays a link"),
        ("test_a_stale_journal_never_rolls_back", "A stale journal naming a file that is now another root's pass", "nothing deleted: the pass's own record names its root"),
        ("test_a_journal_that_names_another_root", "A journal that carries another root", "ignored and dropped; nothing deleted"),
        ("test_remove_delete_refuses_another_roots_pass", "`remove --delete` of a pass whose file is another root's pass", "refused before anything changes; root and file byte-identical"),
        ("test_a_sublayer_that_is_not_a_file", "A sublayer that is a FIFO, a device or a folder (under a 60 s bound)", "exit 1, one line naming it; never opened"),
        ("test_a_value_clip_that_is_not_a_file", "A value clip that is a FIFO, a device or a folder: `peaks`, `retime` (under a 60 s bound)", "exit 1, one line naming it; never opened"),
        ("test_a_pass_that_is_not_a_file", "A pass file that is a FIFO, a device or a folder: `passes`, `--json`, `mute`, `--onto`", "listed with 'not a regular file'; never opened, nothing hangs"),
        ("test_a_root_or_sketch_that_is_not_a_file", "A root or sketch that is a FIFO, a device or a folder", "exit 1, one line; never opened"),
        ("test_a_crate_with_a_prim_spec_usd_cannot_read", "A usdc with one byte changed so that a prim spec cannot be read (USD's asset listing aborted on it)", "exit 1, one line 'the file is damaged'; no abort, nothing written"),
        ("test_without_a_display", "`record --device mouse` and `view` with no display", "exit 1, one line with GLFW's own reason (no pyGLFW warning beside it); no sketch file"),
        ("test_a_finished_write_exits_0", "stdout closed (`>&-`) or full (`> /dev/full`) after a write", "exit 0, at most one line saying the files are whole; files whole; nothing printed into an opened file"),
        ("test_a_hostile_shot_name", "A 300-character or newline shot name", "one line, no traceback"),
        ("test_a_hostile_output_name", "`-o` 300 characters long, with a newline, or not UTF-8", "exit 2, one line; nothing written"),
        ("test_a_prim_path_that_is_not_utf8", "A prim path that is not UTF-8", "exit 2, one line"),
        ("test_a_50000_deep_view", "`--view` a 50,000-deep JSON array", "one line under 600 characters, no traceback"),
        ("test_an_unknown_pass_number", "`passes ROOT mute 99999`", "one short line naming the passes as runs"),
        # temporaries, journals, --force, and every file a shot names
        ("test_links_planted_at_the_next_pids", "Symlinks planted, for the next 1,000 pids, at the names a pid-named temporary of the pass, root and journal would take, all leading outside",
         "pass and root written whole as regular files in the folder (temporaries have random names, made O_EXCL|O_NOFOLLOW); the outside file unchanged"),
        ("test_a_users_hidden_file_named_like_a_temporary", "`.budget.tmp-2019.xlsx`, and a temporary-shaped file with no owner, beside the output", "both kept byte for byte"),
        ("test_a_dead_writers_temporaries_are_removed", "A writer killed inside its write, beside a live one", "the dead writer's owner and temporary removed, the live one's kept"),
        ("test_a_rewrite_keeps_the_files_mode", "`chmod 600 root.usda`, then mute, unmute, `--onto`", "the root stays 0600; a new pass gets the umask's mode"),
        ("test_a_journal_naming_a_kept_pass", "A journal (old form, or with the file's true size and hash) naming a pass `remove` kept, then an unrelated mute",
         "nothing deleted (the root numbered that pass before); the unprovable journal set aside with one warning"),
        ("test_a_journal_naming_a_file_in_another_folder", "A journal naming a pass-shaped copy in another folder", "nothing deleted; the journal set aside with a warning"),
        ("test_a_pass_whose_content_differs_from_the_journal", "A journal whose recorded size and hash differ from the file at its name", "the file kept; the journal set aside"),
        ("test_force_never_overwrites_an_unselected_variants_asset", "`-o asset_b.usda --force` / `--root asset_b.usda --force`, the asset of an unselected variant",
         "exit 1, one line 'one of your own layers'; every file byte-identical"),
        ("test_force_never_overwrites_a_layer_usd_cannot_parse", "`--root broken.usda --force`, a sublayer USD cannot parse", "exit 1, one line; every file byte-identical"),
        ("test_force_never_overwrites_the_sketch", "`--sketch take.usda -o take.usda --force` (`retime` and `--onto`)", "exit 1, one line; the sketch unchanged"),
        ("test_the_output_never_becomes_the_shots_missing_sublayer", "`-o future.usda` where the shot sublayers a missing `./future.usda`", "exit 1, one line; nothing written"),
        ("test_a_fifo_named_any_way", "A FIFO reached as a package (`@./pkg.usdz[inner.usda]@`), through `expressionVariables`, or through `PXR_AR_DEFAULT_SEARCH_PATH`: `peaks`, `retime` (30 s bound)",
         "exit 1, one line naming it; never opened"),
        ("test_a_missing_value_clip_is_named", "A target animated only by a value clip whose file is missing", "exit 1, one line naming the clip (not '0 key(s)')"),
        ("test_remove_delete_refuses_while_another_root", "`cp rootA.usda rootC.usda; passes rootA.usda remove 1 --delete`", "exit 1, one line naming rootC; every file byte-identical"),
        ("test_a_shot_folder_copied_moved_or_renamed", "A shot folder copied, moved or renamed whole, then list, mute, unmute, `--onto`, `remove --delete` there",
         "every command works there; after a copy the original is byte-identical"),
        ("test_a_pass_recording_its_root_by_absolute_path", "A pass record naming its root by absolute path (as written before)", "listed and deleted in place as before"),
        ("test_a_400_digit_sample", "A sketch sample written as a 400-digit integer", "exit 1, one line naming the sample"),
        ("test_a_write_with_stderr_closed", "stderr closed (`2>&-`)", "exit 0; pass and root written"),
        ("test_a_reader_gone_after_a_complete_write", "stdout a pipe whose reader is gone (`| head -0`)", "exit 0, nothing said; the pass whole"),
        ("test_a_view_nested_50000_deep_is_one_line", "`--view '{\"matrix\": [[[…]]]}'` nested 50,000 deep", "exit 2, one line"),
        ("test_a_usda_syntax_error", "A `.usda` syntax error", "exit 1, one line with USD's line and column"),
        ("test_text_that_is_not_utf8", "Latin-1 bytes in a prim name or a doc string", "exit 1, one line naming the file, line and column"),
        ("test_a_damaged_usdz", "A usdz whose inner layer holds bytes that are not UTF-8", "exit 1, one line naming package[inner], line and column"),
        ("test_a_key_at_minus_1e184", "A time sample at -1e184 in the shot", "exit 1, one line naming the attribute, layer and time"),
        ("test_a_view_matrix_of_1e308", "`--view '{\"matrix\": [1e308, …]}'`", "exit 2, one line; no numpy warning"),
        ("test_group_slash", "`--group /`", "exit 2, one line naming the pseudo-root"),
        ("test_demo_in_a_deleted_current_folder", "`demo` in a deleted current folder", "exit 1, one line saying so"),
        ("test_a_multi_line_usd_warning", "A USD diagnostic with newlines in it", "one warning line, not fragments"),
        ("test_stamps_too_close", "200,000 distinct time stamps a nanosecond apart", "one line: the stroke lasts 0.0002 s, check the units"),
        ("test_not_a_root_suggests", "`passes shot.usda` (a shot, not a root)", "one line suggesting a root beside the shot"),
        ("test_a_sketch_with_too_many_samples", "A sketch with more rows than a sketch may hold", "refused from its bytes before parsing, at under 2.2x the file's size in memory"),
    ):
        n, lost = _status(outcomes, prefix)
        rows.append((title, f"{n}", did, lost))
    return [tuple(_short(c) for c in r) for r in rows]


def _short(text: str) -> str:
    import re

    return re.sub(r"/tmp/pytest-of-[^/]+/pytest-\d+/[^/ ]+/", "…/", text)


def render(rows, args, seconds: float, tail: str) -> str:
    now = dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    out = [
        "# Reliability report",
        "",
        "Generated by `python scripts/reliability.py"
        + (" --quick" if args.quick else f" --kills {args.kills} --races {args.races} --fuzz {args.fuzz}") + "` "
        f"on {now} ({platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
        f"{'root' if os.geteuid() == 0 else 'not root'}); the suites took {seconds / 60:.1f} min. Re-run it to refresh this file.",
        "",
        "Every fault and bad input below is tried by `tests/reliability/` (CI runs the same tests with a smaller budget: "
        "200 kills, 50 races, 60 cases per fuzz suite, fixed seeds). *Lost* is what the user lost: it must be nothing.",
        "",
        "| Fault or bad input | Cases | What the tool did | Lost |",
        "|---|---|---|---|",
    ]
    for r in rows:
        out.append("| " + " | ".join(c.replace("|", "\\|").replace("\n", " ") for c in r) + " |")
    out += ["", f"pytest: {tail.splitlines()[-1] if tail else '?'}", ""]
    return "\n".join(out)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--kills", type=int, default=1000)
    ap.add_argument("--races", type=int, default=200)
    ap.add_argument("--fuzz", type=int, default=1000)
    ap.add_argument("--quick", action="store_true", help="the CI budget")
    ap.add_argument("--out", default=str(REPO / "docs" / "RELIABILITY.md"))
    args = ap.parse_args()
    if args.quick:
        args.kills, args.races, args.fuzz = 200, 50, 60
    with tempfile.TemporaryDirectory(prefix="usdretime-reliability-") as tmp:
        records, outcomes, seconds, tail = run_suites(args.kills, args.races, args.fuzz, Path(tmp))
    text = render(table(records, outcomes), args, seconds, tail)
    Path(args.out).write_text(text)
    print(text)
    failed = [k for k, v in outcomes.items() if v == "FAILED"]
    return 1 if failed or not outcomes else 0


if __name__ == "__main__":
    sys.exit(main())
