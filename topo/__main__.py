"""``python -m topo`` runs the command line."""

import sys

from topo.cli import main

sys.exit(main())
