"""File formats: TUM trajectories, map_server maps, dataset readers, world importers."""
