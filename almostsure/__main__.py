"""``python -m almostsure``: the command line."""

import sys

from almostsure.cli import main

sys.exit(main())
