"""``python -m slam_uav`` runs the command line."""

import sys

from slam_uav.cli import main

sys.exit(main())
