"""The ``cdt`` command: one module per subcommand, each a thin call into the library."""

from __future__ import annotations

import os
import sys

import typer

from cdt_cli.cli import get_goal, plan, render
from cdt_cli.cli.build_map import build_map
from cdt_cli.cli.cache import cache_clear, cache_list
from cdt_cli.cli.distance_field import distance_field
from cdt_cli.cli.export import export
from cdt_cli.cli.info import info
from cdt_cli.cli.set_init import set_init
from cdt_cli.errors import CdtError

app = typer.Typer(
    name="cdt",
    help="Globally optimal 2D paths from one start to every point (CDT-Dijkstra).\n\n"
    "build-map once per map, set-init once per start, then get-goal for any number of goals.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)
app.command("build-map")(build_map)
app.command("set-init")(set_init)
app.command("info")(info)


def _argparse_command(name: str, module, usage: str) -> None:
    """List an argparse-parsed command (repeated --goal X Y) in the typer app's help."""

    def entry(ctx: typer.Context) -> None:
        module.main(ctx.args)

    app.command(
        name,
        help=f"{module.HELP}\n\nUsage: cdt {name} {usage} (see cdt {name} --help)",
        context_settings={"ignore_unknown_options": True, "allow_extra_args": True},
        add_help_option=False,
    )(entry)


_argparse_command("get-goal", get_goal, "INIT [--goal X Y]... [--goals FILE|-] [--format ...]")


app.command("export")(export)
_argparse_command("render", render, "MAP -o X.png [--init INIT] [--goal X Y]... [--distance]")
app.command("distance-field")(distance_field)
_argparse_command("plan", plan, "INPUT --start X Y [--goal X Y]... [build-map options]")


cache_app = typer.Typer(help="The cache of built maps and SetInits used by cdt plan.")
cache_app.command("list")(cache_list)
cache_app.command("clear")(cache_clear)
app.add_typer(cache_app, name="cache")


def main() -> None:
    """Entry point: bad input is one line on stderr and exit code 2, never a traceback."""
    args = sys.argv[1:]
    try:
        if args[:1] == ["get-goal"]:
            # the query path: parsed directly, without building the typer app
            get_goal.main(args[1:])
        elif args[:1] == ["plan"]:
            plan.main(args[1:])
        else:
            app(args=args, prog_name="cdt")
    except CdtError as e:
        print(f"cdt: error: {e}", file=sys.stderr)
        sys.exit(2)
    except KeyboardInterrupt:
        print("cdt: interrupted", file=sys.stderr)
        sys.exit(130)
    except BrokenPipeError:
        sys.exit(0)
    except Exception as e:  # an internal error: still one line, exit 1
        if os.environ.get("CDT_DEBUG"):
            raise
        print(
            f"cdt: internal error: {type(e).__name__}: {e} (set CDT_DEBUG=1 for details)",
            file=sys.stderr,
        )
        sys.exit(1)
