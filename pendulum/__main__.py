"""``python -m pendulum`` runs the command line."""

import sys

from pendulum.cli import main

sys.exit(main())
