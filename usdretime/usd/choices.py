"""What ``--instances`` takes, in a module that imports nothing.

The CLI's parser reads it here, so building the parser (``usdretime --help``, a usage error, every
command's start) loads neither ``usdretime.usd.instances`` nor dataclasses.
"""

from __future__ import annotations

INSTANCE_CHOICES = ("skip", "prototype")
"""What ``--instances`` (and ``collect``'s ``instances``) takes: skip prims inside instances, or retime their prototype's source."""
