"""``python -m terratrac``: the command line."""

import sys

from terratrac.cli import main

sys.exit(main())
