"""The one error type for mistakes a user can make (bad world, config, file, output)."""


class UserError(Exception):
    """A problem the user can fix; the CLI prints its message as one line and exits with 2."""
