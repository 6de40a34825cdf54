"""``python -m planecam.cli``: the same as the ``planecam`` command."""

import sys

from . import main

sys.exit(main())
