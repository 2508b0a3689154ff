"""Errors the CLI reports as one line with a non-zero exit (never a traceback).

HarnessError: bad input found at run time (a missing or corrupt checkpoint, an
unknown aircraft, an unknown site). ConfigError (harness.config) is its
subclass for bad spec files and values.
"""


class HarnessError(Exception):
    """A user-facing error: its message is the whole story, printed as one line."""

    exit_code = 2
