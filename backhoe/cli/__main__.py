"""``python -m backhoe.cli``: the ``backhoe`` command."""

import sys

from backhoe.cli import main

sys.exit(main())
