"""Navigation algorithms: each reads (pose estimate, grid, latest scan) and returns a setpoint."""
