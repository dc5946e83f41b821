"""User-error types. Every stage raises these; the CLI turns them into `error:` lines."""

import argparse


class UserError(Exception):
    """Bad input from a user (file, option, value). The message is one sentence
    that names the file/row/column/option at fault and what was expected."""

    exit_code = 2


class InputFileError(UserError):
    """A file that cannot be read or parsed, or whose content is out of range."""


class ParameterError(UserError):
    """An unknown parameter key or a value of the wrong type or out of range."""


class ReplayDiverged(UserError):
    """A forward replay whose simulation left every posture (an angle a turn away, a
    non-finite state, or one MuJoCo reset for bad accelerations); t_s: when [s]."""

    def __init__(self, message: str, t_s: float):
        super().__init__(message)
        self.t_s = t_s


class ArgumentParser(argparse.ArgumentParser):
    """argparse that reports bad arguments as a UserError (one `error:` line, exit 2)
    instead of printing usage and exiting: every command-line parser of mjfinger. No
    abbreviations: `replay --open-loop` was taken silently as `--open-loop-muscles`."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)

    def error(self, message: str):  # argparse's hook for a bad argument
        raise UserError(f"{self.prog}: {message}")
