"""``python -m almostsure``: the command line."""

import sys

from almostsure import entry

sys.exit(entry())
