"""Shared by the hostile-input tests (on ``sys.path`` through pytest's ``pythonpath``)."""

from __future__ import annotations

from slam_uav.errors import UserError


def result_or_user_error(fn, *args, **kwargs):
    """``fn(*args, **kwargs)``, or the UserError it raised (asserted to be one non-empty
    line)."""
    try:
        return fn(*args, **kwargs)
    except UserError as exc:
        text = str(exc)
        assert text and "\n" not in text, repr(text)
        return exc
