"""``python -m golfer`` runs the command line."""

import sys

from golfer.cli.main import main

sys.exit(main())
