"""``python -m reachrl.cli``: the ``reachrl`` command."""

import sys

from . import main

sys.exit(main())
