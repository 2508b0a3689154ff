"""Errors the CLI reports as one line with a non-zero exit (never a traceback).

HarnessError: bad input found at run time (a missing or corrupt checkpoint, an
unknown aircraft, an unknown site). ConfigError (harness.config) is its
subclass for bad spec files and values.
"""


class HarnessError(Exception):
    """A user-facing error: its message is the whole story, printed as one line."""

    exit_code = 2


def require_extra(module: str, extra: str, feature: str):
    """Import and return ``module``, an optional dependency; where it is not
    installed, a HarnessError naming the extra that brings it
    (``pip install 'harness[EXTRA]'``, pyproject.toml's optional-dependencies)."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        raise HarnessError(f"{feature} needs the Python package {module!r}, which is not installed; "
                           f"install it with: pip install 'harness[{extra}]'") from None
