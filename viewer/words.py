"""What the viewer says, in the viewer's own words: the keys and controls that do what a CLI option names, in
text its font renders (Dear ImGui's default font covers Latin-1 only, so an em dash showed as "?").

The core's messages name command-line options (``--match``, ``--threshold``, ``--accept-doubtful``); in the
window the same advice names the key or control. Pure functions over strings.
"""

from __future__ import annotations

import re

# each CLI option the core's messages name, and what does the same in the window
KEYS_FOR_OPTIONS: tuple[tuple[str, str], ...] = (
    (r"--match peaks or dp", "another method (M)"),
    (r"--match dp or peaks", "another method (M)"),
    (r"--match (auto|peaks|dp)", r"method \1 (M)"),
    (r"--match", "the method (M)"),
    (r"another --threshold", "another threshold ([ and ])"),
    (r"--threshold", "the threshold ([ and ])"),
    (r"write it anyway with --accept-doubtful", "write it anyway (S, then Y)"),
    (r"--accept-doubtful", "write it anyway (S, then Y)"),
    (r"--path-peaks|--sketch-peaks", "the markers (click one to remove it, Shift+click a curve to add one)"),
    (r"--point( N)?", "another target (Tab, or click its geometry)"),
    (r"--target( PRIM)?", "the target (Tab, or click its geometry)"),
    (r"--joint( JOINT| NAME)?", "another joint (click it)"),
    (r"--view( V)?", "another view (1-5)"),
    (r"--snap( 1)?", "snap (N)"),
    (r"--(start|end) (first|last|[0-9.]+) times that reading", "E switches to that reading"),
    (r"--(start|end)( (auto|first|last|[0-9.]+))?", "the other reading (E)"),
    (r"--range", "timing options: only a range of keys"),
    (r"--blend", "timing options: blend"),
    (r"--ease", "timing options: ease in-betweens"),
    (r"--no-ripple", "timing options: ripple later keys (off)"),
)
ASCII_FOR: dict[str, str] = {
    "\u2014": "-", "\u2013": "-", "\u2212": "-", "\u2192": "->", "\u2190": "<-", "\u2194": "<->", "\u2265": ">=",
    "\u2264": "<=", "\u2248": "~", "\u2026": "...", "\u2018": "'", "\u2019": "'", "\u201c": '"', "\u201d": '"',
    "\u00b7": ".", "\u2022": "*", "\u2009": " ", "\u00a0": " ", "\u221e": "inf", "\u2206": "d", "\u0394": "d",
}


def renderable(text: str) -> str:
    """``text`` with every character outside Latin-1 (what the panel's font draws) written in ASCII."""
    return "".join(ASCII_FOR.get(ch, ch if ord(ch) < 256 else "?") for ch in text)


def viewer_words(text: str) -> str:
    """A core message as the window says it: its CLI options named by the keys and controls, in renderable text."""
    for pattern, words in KEYS_FOR_OPTIONS:
        text = re.sub(pattern, words, text)
    return renderable(text)
