"""``python -m slam_uav`` runs the command line."""

from slam_uav.cli import entry

entry()
