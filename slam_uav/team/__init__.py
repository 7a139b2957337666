"""Several UAVs: the messages they exchange, map sharing and goal allocation (no physics, no
ground truth: the radio link that carries the messages is :mod:`slam_uav.sim.radio`)."""
