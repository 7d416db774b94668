"""``python -m quadtrack``: the command line (``quadtrack.tools.cli``)."""

import sys

from quadtrack.tools.cli import main

sys.exit(main())
