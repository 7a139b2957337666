"""slam_uav: a PyBullet quadrotor, GTSAM SLAM and the exploration planners of Oral et al. (2020)."""

__version__ = "0.1.0"
