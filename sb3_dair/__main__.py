"""``python -m sb3_dair``: see :mod:`sb3_dair.cli`."""

import sys

from sb3_dair.cli import main

sys.exit(main())
