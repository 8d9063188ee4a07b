"""The ``cdt`` command: one module per subcommand, each a thin call into the library.

``set-init``, ``get-goal``, ``pairs``, ``plan`` and ``render`` parse their own arguments
(``--start X Y`` and ``--goal X Y`` repeat);
the query command goes straight to its module, so answering a goal never imports typer.
"""

from __future__ import annotations

import importlib
import os
import sys

from cdt_cli.errors import CdtError

# argparse-parsed commands: name -> (module, usage line for the command list)
ARGPARSE_COMMANDS = {
    "set-init": ("set_init", "MAP --start X Y [--start X Y]... -o X.cdtinit [--json]"),
    "get-goal": ("get_goal", "INIT [--goal X Y]... [--goals FILE|-] [--format ...]"),
    "render": ("render", "MAP -o X.png [--init INIT] [--goal X Y]... [--distance]"),
    "plan": ("plan", "INPUT --start X Y [--goal X Y]... [build-map options]"),
    "pairs": ("pairs", "MAP (--pairs FILE|- | --scen FILE.scen) [--jobs N] [--format ...]"),
}


def _module(name: str):
    return importlib.import_module(f"cdt_cli.cli.{ARGPARSE_COMMANDS[name][0]}")


def build_app():
    """The typer app of every subcommand (built only when a typer command runs)."""
    import typer

    from cdt_cli.cli.build_map import build_map
    from cdt_cli.cli.cache import cache_clear, cache_list
    from cdt_cli.cli.distance_field import distance_field
    from cdt_cli.cli.export import export
    from cdt_cli.cli.info import info

    app = typer.Typer(
        name="cdt",
        help="Globally optimal 2D paths from one start to every point (CDT-Dijkstra).\n\n"
        "build-map once per map, set-init once per start, then get-goal for any number of "
        "goals.",
        no_args_is_help=True,
        add_completion=False,
        pretty_exceptions_enable=False,
        context_settings={"help_option_names": ["-h", "--help"]},
    )

    def listed(name: str) -> None:
        """List an argparse command in the app's help; it runs through its own parser."""
        module = _module(name)

        def entry(ctx) -> None:
            module.main(ctx.args)

        entry.__annotations__ = {"ctx": typer.Context, "return": None}

        app.command(
            name,
            help=f"{module.HELP}\n\nUsage: cdt {name} {ARGPARSE_COMMANDS[name][1]} "
            f"(see cdt {name} --help)",
            context_settings={"ignore_unknown_options": True, "allow_extra_args": True},
            add_help_option=False,
        )(entry)

    app.command("build-map")(build_map)
    listed("set-init")
    app.command("info")(info)
    listed("get-goal")
    listed("pairs")
    app.command("export")(export)
    listed("render")
    app.command("distance-field")(distance_field)
    listed("plan")
    cache_app = typer.Typer(help="The cache of built maps and SetInits used by cdt plan.")
    cache_app.command("list")(cache_list)
    cache_app.command("clear")(cache_clear)
    app.add_typer(cache_app, name="cache")
    return app


def main() -> None:
    """Entry point: bad input is one line on stderr and exit code 2, never a traceback."""
    args = sys.argv[1:]
    try:
        if args[:1] and args[0] in ARGPARSE_COMMANDS:
            _module(args[0]).main(args[1:])
        else:
            build_app()(args=args, prog_name="cdt")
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
