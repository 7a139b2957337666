"""pybullet collision filter bits shared by the vehicles and the ray-cast sensors.

Bullet puts static bodies in group 2 and dynamic ones in group 1. Each vehicle gets a group
bit of its own (:func:`vehicle_group`; vehicle 0 has ``VEHICLE_GROUP``) so that a vehicle's
sensor rays (mask :func:`sensor_ray_mask`) pass through its own airframe but hit its
teammates', while every airframe still collides with everything (``VEHICLE_MASK``).
"""

VEHICLE_GROUP = 8
MAX_VEHICLES = 8
VEHICLE_MASK = -1
SENSOR_RAY_MASK = -1 ^ VEHICLE_GROUP
"""Vehicle 0's sensor rays (the mask of a single-vehicle run)."""


def vehicle_group(index: int) -> int:
    """The collision group bit of vehicle ``index`` (0 .. ``MAX_VEHICLES`` - 1)."""
    if not 0 <= index < MAX_VEHICLES:
        raise ValueError(f"vehicle index must be in [0, {MAX_VEHICLES}), got {index}")
    return VEHICLE_GROUP << index


def sensor_ray_mask(index: int) -> int:
    """The ray mask of vehicle ``index``'s sensors: everything but its own airframe."""
    return -1 ^ vehicle_group(index)
