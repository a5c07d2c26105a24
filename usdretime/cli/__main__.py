"""``python -m usdretime.cli``: the same as the ``usdretime`` command."""

import sys

from usdretime.cli.dispatch import main

sys.exit(main())
