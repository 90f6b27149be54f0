"""Errors meant for the person at the command line: one line each, no traceback (unless --debug)."""


class UserError(Exception):
    """A bad argument or a refused parameter: printed as one line, exit status 2."""

    exit_status = 2


class RunError(Exception):
    """An FMU call failed while running with accepted arguments: one line, exit status 1."""

    exit_status = 1
