"""How every command-line tool ends: an expected error as one line and an exit status."""

from __future__ import annotations

from collections.abc import Callable
import os
import sys


def run_command(prog: str, command: Callable[[], int], errors: tuple[type[BaseException], ...],
                code: int = 2, interrupted: str | None = None) -> int:
    """command()'s exit status. An exception of one of `errors` is printed to stderr as
    '<prog>: error: <message>' (the message is written for the person at the terminal) and
    gives `code`. With `interrupted` a str, Ctrl-C prints '<prog>: interrupted<interrupted>'
    and gives 130; with None it is not caught. A reader that stops reading (`| head`) ends
    the command quietly, as it would a Unix tool: status 141, like a SIGPIPE."""
    try:
        return command()
    except BrokenPipeError:
        # the interpreter's own flush at exit would fail again on the closed pipe
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except errors as error:
        print(f'{prog}: error: {error}', file=sys.stderr)
        return code
    except KeyboardInterrupt:
        if interrupted is None:
            raise
        print(f'{prog}: interrupted{interrupted}', file=sys.stderr)
        return 130
