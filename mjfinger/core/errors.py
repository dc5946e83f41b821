"""User-error types. Every stage raises these; the CLI turns them into `error:` lines."""

import argparse
import difflib
import re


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
        """Raise the bad-argument message as a UserError (never returns), with the nearest choice of a mistyped one."""
        choice = re.search(r"invalid choice: '([^']*)' \(choose from (.*)\)", message)
        if choice:  # name the nearest choice: `mjfinger rn` -> did you mean run?
            options = re.findall(r"'([^']*)'", choice[2])
            near = difflib.get_close_matches(choice[1], options, n=1, cutoff=0.5)
            if near:
                message += f"; did you mean {near[0]!r}?"
        raise UserError(f"{self.prog}: {message}")

    def parse_known_args(self, args=None, namespace=None):
        """An option that does not exist is named before a required one is missed:
        `run pinch --otu x` says --otu, not "required: --out"."""
        argv = list(args) if args is not None else None
        if argv is not None:
            known = {o for a in self._actions for o in a.option_strings}
            for a in argv:
                if a == "--":
                    break
                name = a.split("=", 1)[0]
                if name.startswith("--") and name not in known and not self._subparsers_take(argv, a):
                    near = difflib.get_close_matches(name, sorted(known), n=1, cutoff=0.6)
                    self.error(f"unrecognized option {name}" + (f"; did you mean {near[0]}?" if near else ""))
        return super().parse_known_args(argv, namespace)

    def _subparsers_take(self, argv: list, arg: str) -> bool:
        """Whether `arg` comes after a subcommand name of this parser (its own parser checks it)."""
        for action in self._actions:
            if isinstance(action, argparse._SubParsersAction):
                for k, a in enumerate(argv):
                    if a in action.choices:
                        return argv.index(arg) > k
        return False
