"""File formats only (no world, no simulator): TUM trajectories, map_server maps, HouseExpo and
Plaza readers, atomic writes. :mod:`slam_uav.world` turns plans and maps into worlds."""
