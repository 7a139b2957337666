"""World specs (YAML) and the URDF generated from them; installed as ``slam_uav.worlds``."""
