"""User-facing errors: printed as one line without a traceback.

``exit_code`` is the process exit status the CLI uses: 2 for bad input refused before a run
starts (the usual status of a command-line usage error), 1 for a run that started and failed.
"""


class DrlzooError(Exception):
    """A problem with the user's input (config, environment, checkpoint) that we can explain."""

    exit_code = 2


class ConfigError(DrlzooError):
    """A config value is invalid; the message names the key and the valid choices."""


class RunFailedError(DrlzooError):
    """A started run had to stop (status ``failed``); its last good checkpoint is kept."""

    exit_code = 1


class NonFiniteError(RunFailedError):
    """A loss or a parameter became NaN or infinite; the message names it and the step."""


class CheckpointWriteError(RunFailedError):
    """Writing a checkpoint failed (full disk, quota, I/O error); the previous one is intact."""
