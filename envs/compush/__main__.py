"""``python -m compush``: the same as the ``compush`` command."""

import sys

from compush.cli.commands import main

sys.exit(main())
