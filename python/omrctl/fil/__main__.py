"""``python -m omrctl.fil``: see :mod:`omrctl.fil.cli`."""

import sys

from .cli import main

sys.exit(main())
