"""Sweeps: many missions in worker processes, results gathered for tables and figures."""
