"""The ``cdt`` command: one module per subcommand, each a thin call into the library.

``set-init``, ``get-goal``, ``pairs``, ``plan`` and ``render`` parse their own arguments
(``--start X Y`` and ``--goal X Y`` repeat);
the query command goes straight to its module, so answering a goal never imports typer.
"""

from __future__ import annotations

import contextlib
import errno
import importlib
import os
import sys

from cdt_cli.errors import CdtError, shown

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
    """Entry point: bad input is one line on stderr and exit code 2, never a traceback.

    An OSError (a file that cannot be read or written, a full disk, closed output) is the
    environment, not a bug: exit 2 naming the file. Exit 1 is for internal errors only, and
    their traceback is shown with ``--debug`` (or ``CDT_DEBUG=1``).
    """
    args = sys.argv[1:]
    debug = "--debug" in args or bool(os.environ.get("CDT_DEBUG"))
    args = [a for a in args if a != "--debug"]
    if not debug:
        import warnings

        warnings.simplefilter("ignore", RuntimeWarning)  # numpy noise on extreme inputs
    try:
        if sys.stdout is None:
            raise CdtError("standard output is closed")
        if args[:1] and args[0] in ARGPARSE_COMMANDS:
            _module(args[0]).main(args[1:])
        else:
            build_app()(args=args, prog_name="cdt")
        sys.stdout.flush()  # a full disk or closed pipe shows here, not at interpreter exit
    except CdtError as e:
        _fail(f"cdt: error: {e}", 2)
    except KeyboardInterrupt:
        _fail("cdt: interrupted", 130)
    except BrokenPipeError:
        _quiet_stdout()
        sys.exit(0)
    except OSError as e:
        if debug:
            raise
        _fail(f"cdt: error: {_os_error_text(e)}", 2)
    except MemoryError:
        if debug:
            raise
        _fail("cdt: error: out of memory (the input needs more than this machine allows)", 2)
    except Exception as e:  # an internal error: still one line, exit 1
        if debug:
            raise
        _fail(
            f"cdt: internal error: {type(e).__name__}: {shown(e, 300)} (run with --debug "
            "for details)",
            1,
        )


def _os_error_text(e: OSError) -> str:
    what = e.strerror or str(e)
    if e.filename is not None:
        return f"{shown(e.filename)}: {what}"
    if e.errno in (errno.ENOSPC, errno.EPIPE, errno.EBADF, errno.EIO):
        return f"cannot write the output: {what}"
    return what


def _fail(message: str, code: int) -> None:
    _quiet_stdout()
    with contextlib.suppress(Exception):
        print(message, file=sys.stderr, flush=True)
    sys.exit(code)


def _quiet_stdout() -> None:
    """Drop output that cannot be written any more, so that Python's own flush at exit does not
    print a second message (or change the exit code) for a full disk or a closed pipe."""
    with contextlib.suppress(Exception):
        sys.stdout.flush()
    with contextlib.suppress(Exception):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
