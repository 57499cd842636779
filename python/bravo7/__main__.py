"""``python -m bravo7``: the ``bravo7`` command."""

import sys

from .cli import main

sys.exit(main())
