"""The ``touchdown`` click group and its global ``--import`` option (model §9).

Every command module registers on this group (``@cli.command()``); :mod:`touchdown.cli`
imports those modules and holds the entry point.
"""

from __future__ import annotations

import click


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
