"""The ``touchdown`` command (model §9): :func:`main`, the entry point.

The group is :data:`touchdown.cli.group.cli`; the commands live in the modules imported
below, and each imports the group from :mod:`touchdown.cli.group`, never from this package,
so that every import points one way.
"""

from __future__ import annotations

import os
import shlex
import sys

import click

from touchdown.cli.group import cli
from touchdown.errors import TouchdownError

#: click ≥ 8.2 raises this for a bare group command (older click prints the help itself).
_NO_ARGS: tuple[type[click.UsageError], ...] = tuple(
    getattr(click.exceptions, name)
    for name in ("NoArgsIsHelpError",)
    if hasattr(click.exceptions, name)
)


def main(argv: list[str] | None = None) -> int:
    """Console entry point: bad input of any kind is one stderr line and a non-zero exit."""
    try:
        cli.main(args=argv, prog_name="touchdown", standalone_mode=False)
    except click.exceptions.Exit as exc:
        return int(exc.exit_code)
    except _NO_ARGS as exc:  # bare ``touchdown`` asks for the help, as --help does
        click.echo(exc.format_message())
        return 0
    except click.UsageError as exc:
        click.echo(f"touchdown: error: {exc.format_message()}".replace("\n", " "), err=True)
        return 2
    except (TouchdownError, click.ClickException) as exc:
        message = exc.format_message() if isinstance(exc, click.ClickException) else str(exc)
        click.echo(f"touchdown: error: {message}".replace("\n", " "), err=True)
        return 2
    except OSError as exc:  # a file that cannot be read or written, a full disk
        click.echo(f"touchdown: error: {exc}".replace("\n", " "), err=True)
        return 1
    except MemoryError:
        click.echo("touchdown: error: out of memory (is the grid or z0 very large?)", err=True)
        return 1
    except (click.Abort, KeyboardInterrupt):
        click.echo(f"touchdown: interrupted{_resume_hint(argv)}", err=True)
        return _interrupted_exit(argv)
    except SystemError as exc:
        if not _interrupted(exc):
            raise
        click.echo(f"touchdown: interrupted{_resume_hint(argv)}", err=True)
        return _interrupted_exit(argv)
    return 0


def _interrupted_exit(argv: list[str] | None) -> int:
    """Exit status 130 of a Ctrl-C. The console command (``argv`` not given) leaves at once:
    by then every finished shard is renamed and the workers are stopped, and tearing down an
    interpreter that ran compiled kernels takes over a second, which a Ctrl-C should not.
    """
    if argv is None:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(130)
    return 130


def _interrupted(exc: BaseException) -> bool:
    """Whether ``exc`` stands for a Ctrl-C: a compiled kernel that a KeyboardInterrupt reaches
    returns with it set, and Python raises a SystemError caused by it instead.
    """
    seen: set[int] = set()
    cause: BaseException | None = exc
    while cause is not None and id(cause) not in seen:
        if isinstance(cause, KeyboardInterrupt):
            return True
        seen.add(id(cause))
        cause = cause.__cause__ or cause.__context__
    return False


#: Commands whose interrupted run continues with ``--resume`` (finished shards are kept).
RESUMABLE = ("run", "reproduce")


def _resume_hint(argv: list[str] | None) -> str:
    """``; continue with: touchdown run … --resume`` for an interrupted resumable command."""
    args = list(sys.argv[1:] if argv is None else argv)
    if not args or args[0] not in RESUMABLE:
        return ""
    if "--resume" not in args:
        args.append("--resume")
    return f"; finished shards are kept, continue with: {shlex.join(['touchdown', *args])}"


from touchdown.cli import experiments as _experiments  # noqa: E402,F401  (run/report/reproduce)
from touchdown.cli import learn as _learn  # noqa: E402,F401  (train/tune)
from touchdown.cli import run as _run  # noqa: E402,F401  (terrain/episode/compare)
from touchdown.cli import show as _show  # noqa: E402,F401  (registers show)
from touchdown.cli import view as _view  # noqa: E402,F401  (registers view)

__all__ = ["cli", "main"]
