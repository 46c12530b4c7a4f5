"""The ``touchdown`` command (model §9). Commands live in the modules imported below."""

from __future__ import annotations

import shlex
import sys

import click

from touchdown.errors import TouchdownError


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="touchdown")
@click.option(
    "--import",
    "imports",
    multiple=True,
    metavar="MODULE",
    help="Import this module first: your own registered scores, policies or terrain "
    "generators (repeatable; looked up from the current folder too).",
)
def cli(imports: tuple[str, ...]) -> None:
    """Risk-averse landing-site selection under altitude-limited information."""
    if imports:
        from touchdown.plugins import load_plugins

        load_plugins(imports)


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
        return 130
    except SystemError as exc:
        if not _interrupted(exc):
            raise
        click.echo(f"touchdown: interrupted{_resume_hint(argv)}", err=True)
        return 130
    return 0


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
from touchdown.cli import run as _run  # noqa: E402,F401  (terrain/episode/compare)
from touchdown.cli import show as _show  # noqa: E402,F401  (registers show)
