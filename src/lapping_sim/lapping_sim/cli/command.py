"""How every command-line tool ends: an expected error as one line and an exit status."""

from __future__ import annotations

from collections.abc import Callable
import sys


def run_command(prog: str, command: Callable[[], int], errors: tuple[type[BaseException], ...],
                code: int = 2, interrupted: str | None = None) -> int:
    """command()'s exit status. An exception of one of `errors` is printed to stderr as
    '<prog>: error: <message>' (the message is written for the person at the terminal) and
    gives `code`. With `interrupted` a str, Ctrl-C prints '<prog>: interrupted<interrupted>'
    and gives 130; with None it is not caught."""
    try:
        return command()
    except errors as error:
        print(f'{prog}: error: {error}', file=sys.stderr)
        return code
    except KeyboardInterrupt:
        if interrupted is None:
            raise
        print(f'{prog}: interrupted{interrupted}', file=sys.stderr)
        return 130
