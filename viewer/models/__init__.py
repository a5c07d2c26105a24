"""The viewer's state as small plain models with no GL (usdviewq's way), one per module, tested headless on in-memory stages.

    shot.ShotModel         the stage shown (the shot, or its root once a pass is saved), its times
    selection.Selection    target and group, picked from geometry, typed or checked in the prim tree; the CLI's default group
    capture.Capture        arming, the stroke in progress (pen samples in window pixels, y up), the take
    match.MatchModel       method, threshold, the features on both curves (editable), the Timing or what went wrong
    readings.Readings      both readings of an uncertain start or end (as timed, and the other) and the one in use
    playback.Playback      the preview clock on the *new* timeline; the stage is read at the warp's inverse
    passes.PassesModel     the passes of the root this session writes: save, undo the last, mute
    takes.Takes            every take of the session and its state: drawn, saved as pass N, or its pass removed
    recovery.Journal       the recovery file of the takes in no pass (pen-up, every second of a long take, signals)
    chooser.Chooser        the built-in shots `view` lists when no SHOT is given: highlighted, picked or closed
    session.Session        wires them: pen-up → match → timing → preview; undo/redo; what quitting must ask about

Only ``Session``, ``PassesModel`` and ``Journal`` touch files: passes when asked to save or remove, the journal
whenever a take is in no pass. The names are re-exported
here so the window, the actions and the tests import them from one place.
"""

from usdretime.viewer.models.capture import Capture, stroke_to_sketch
from usdretime.viewer.models.match import (
    CURVE_NAMES,
    MatchModel,
    MatchResult,
    available_methods,
)
from usdretime.viewer.models.passes import PassesModel
from usdretime.viewer.models.playback import Playback
from usdretime.viewer.models.selection import Selection, TreeRow, group_tree, target_for
from usdretime.viewer.models.session import PenUpReport, Session
from usdretime.viewer.models.shot import ShotModel

__all__ = [
    "CURVE_NAMES", "Capture", "MatchModel", "MatchResult", "PassesModel", "PenUpReport", "Playback", "Selection",
    "Session", "ShotModel", "TreeRow", "available_methods", "group_tree", "stroke_to_sketch", "target_for",
]
