"""``python -m parcc``: the same as the ``parcc`` command."""

import sys

from .cli import main

sys.exit(main())
