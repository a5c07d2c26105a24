"""The timing engine: a prepared stroke, a projected path, features, dp, matching, mapping, taps, warp,
range/snap/ease. numpy, scipy and dtaidistance only: no pxr."""
