"""pybullet collision filter bits shared by the vehicle and the ray-cast sensors.

Bullet puts static bodies in group 2 and dynamic ones in group 1. The vehicle gets a group
of its own so the sensors' rays (mask ``SENSOR_RAY_MASK``) pass through the airframe while
the airframe still collides with everything.
"""

VEHICLE_GROUP = 8
VEHICLE_MASK = 0xFF
SENSOR_RAY_MASK = -1 ^ VEHICLE_GROUP
