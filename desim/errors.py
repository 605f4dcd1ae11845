"""User-facing errors: each carries one line that names the field or file and what is allowed."""


class DesimError(Exception):
    """An error caused by the user's input or environment; the CLI prints it and exits with 2."""

    exit_code = 2


class ConfigError(DesimError):
    """A scenario file, a --set override or a command-line value is not acceptable."""


class SumoError(DesimError):
    """SUMO refused an input file or failed during the run."""


class ApplicationError(DesimError):
    """A user application (desim.apps) raised in one of its hooks; the message names it and the hook."""
