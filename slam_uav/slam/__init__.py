"""Estimation: KISS-ICP odometry, the GTSAM factor graph, loop closure, mapping into the grid."""
