"""``python -m nurbsplan`` runs the command line."""

import sys

from nurbsplan.cli import main

sys.exit(main())
