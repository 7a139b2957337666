"""Pure world authoring (numpy, scipy, pydantic, yaml; never pybullet): the world spec and its
geometry, the ground-truth raster, the floor-plan generator, anchor placement, world completion
(starts, anchors), URDF text, and the world sources (shipped names, spec YAML, HouseExpo,
map_server, ``generated:N``). :mod:`slam_uav.sim` loads the URDF into pybullet."""
