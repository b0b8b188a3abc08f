"""Errors that racebench reports to users as one clear line."""


class RacebenchError(Exception):
    """Base class: a problem that is reported to the user without a traceback."""


class InputError(RacebenchError, ValueError):
    """Bad user input: a file, field or parameter that cannot be used. The message names it."""


class PluginError(RacebenchError):
    """A plugin that cannot be found, loaded or registered."""


class SkipRun(RacebenchError):
    """Raised by a plugin to decline a combination; the run is recorded as skipped."""


class Notice(UserWarning):
    """Something a user should know that is not an error (issued with ``warnings.warn``);
    the ``bench`` CLI prints it as one ``notice:`` line."""
