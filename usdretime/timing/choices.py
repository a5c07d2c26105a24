"""The matchers' names and the default noise threshold, in a module that imports nothing.

The engine and the features re-export them; the CLI reads them here so building its parser
(``usdretime --help``, a usage error) loads no numpy, dtaidistance or scipy.
"""

from __future__ import annotations

METHODS = ("auto", "peaks", "dp")
"""Matchers: ``auto`` (dp when the features disagree, the sketch overruns or a peak drifts; otherwise both combined,
recorded as ``peaks+dp``), ``peaks``, ``dp``."""

DEFAULT_THRESHOLD = 0.04
"""Default noise threshold (fraction of each curve's bounding-box diagonal); chosen on the built-in shots."""
