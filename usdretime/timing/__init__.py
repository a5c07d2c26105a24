"""The timing engine: a stroke prepared once (stroke), a projected path (path), one entry point (engine.time_path)
over the matchers (features/peaks, dp, matching's auto, taps, edits), the key mapping and the warp; shaping
(range, snap, ease) runs above it. numpy, scipy and dtaidistance only: no pxr."""
