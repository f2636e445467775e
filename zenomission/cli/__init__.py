"""The ``zenomission`` command line: one module per command, shared options in ``options``.

The core never imports click or rich; only this package does.
"""

from __future__ import annotations

import importlib
import os
import sys

import click

from zenomission import __version__
from zenomission.cli.console import err_console
from zenomission.errors import ZenoError

#: command name -> module under zenomission.cli defining ``command``; imported on use so
#: that each command loads only what it needs (startup time counts in simulation speed).
COMMANDS = {
    "validate": "validate",
    "plan": "plan",
    "backup": "backup",
    "simulate": "simulate",
    "bench": "bench",
    "show": "show",
    "convert": "convert",
    "init": "init",
    "sitl": "sitl",
    "fly": "fly",
    "upload": "upload",
    "ros": "ros",
}


class LazyGroup(click.Group):
    """A group whose commands are imported when first used."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return list(COMMANDS)

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        if cmd_name not in COMMANDS:
            return None
        module = importlib.import_module(f"zenomission.cli.{COMMANDS[cmd_name]}")
        command: click.Command = module.command
        return command


@click.group(
    cls=LazyGroup,
    context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100},
)
@click.option(
    "--version",
    is_flag=True,
    expose_value=False,
    is_eager=True,
    callback=lambda ctx, _param, value: _print_version(ctx, value),
    help="Show the version (and whether the inner loop is compiled) and exit.",
)
def cli() -> None:
    """Plan, check and export pollutant-patch missions for small AUVs and USVs.

    \b
    On the sample lake:
      zenomission validate templates/laghetti_campo.yaml
      zenomission plan templates/laghetti_campo.yaml --start 43.70600,10.47500 -o plan.waypoints
    """


def _print_version(ctx: click.Context, value: bool) -> None:
    """``--version``: the version and what of the simulation's inner loop runs compiled."""
    if not value or ctx.resilient_parsing:
        return
    from zenomission.native import describe

    click.echo(f"zenomission {__version__} ({describe()})")
    ctx.exit()


def main() -> None:
    """Entry point: run the CLI; user errors exit 1 with one message, never a traceback."""
    try:
        cli.main(standalone_mode=False)
    except click.exceptions.Abort:
        err_console.print("aborted")
        sys.exit(130)
    except click.exceptions.Exit as exc:
        sys.exit(exc.exit_code)
    except click.ClickException as exc:
        exc.show()
        sys.exit(exc.exit_code)
    except ZenoError as exc:
        err_console.print(f"[bold red]error:[/] {exc}", highlight=False)
        sys.exit(1)
    except KeyboardInterrupt:
        sys.exit(130)
    except Exception as exc:  # a bug: say so in one line, traceback only on request
        if os.environ.get("ZENOMISSION_DEBUG"):
            raise
        err_console.print(
            f"[bold red]internal error:[/] {type(exc).__name__}: {exc} "
            "(this is a bug in zenomission; set ZENOMISSION_DEBUG=1 for the traceback)",
            highlight=False,
        )
        sys.exit(1)
    sys.exit(0)
