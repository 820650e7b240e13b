"""The warpsph command: validate (a validation case against its exact solution), run (a case
file or a built-in case, writing USD, ParaView and a summary) and study (a sweep of runs on Dask)."""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import tempfile
import textwrap
import traceback
import warnings

from .errors import CapacityError, InstabilityError, ParameterError

#: modules that add sub-commands: each has ``add_commands(subparsers)`` registering parsers
#: whose ``func(args) -> int`` runs them
COMMAND_MODULES = ["warpsph.cli_validate", "warpsph.cli_run", "warpsph.cli_study"]

#: exit status -> what it means (the README's table and ``warpsph --help`` show this)
EXIT_CODES = {
    0: "success",
    1: "a validation target missed (warpsph validate)",
    2: "bad input: a case file, option, value, or a file that cannot be read or written (the message names it)",
    3: "the run stopped unstable (NaN, a particle through a wall, density drift, collapsed time step); "
       "the frames and the last checkpoint are kept",
    4: "internal error: a one-line message; rerun with --debug (or WARPSPH_DEBUG=1) for the traceback",
    130: "interrupted (Ctrl-C, or SIGTERM as a batch scheduler or kill sends it); a run writes a checkpoint "
         "first, resume with warpsph run --resume DIR",
}

#: what Warp prints on a machine without the NVIDIA driver, although the CPU is all it needs
_CUDA_DRIVER_LINE = "Could not find or load the NVIDIA CUDA driver"


def _epilog() -> str:
    rows = [textwrap.fill(text, 88, initial_indent=f"  {code:>3}  ", subsequent_indent=" " * 7)
            for code, text in EXIT_CODES.items()]
    return ("exit status:\n" + "\n".join(rows) + "\n\nwarpsph COMMAND --help shows a command's options; "
            "warpsph run --list the built-in cases.\n--debug (anywhere on the line) shows the traceback of an "
            "internal error.")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="warpsph", description=textwrap.fill(" ".join(__doc__.split()), 88),
                                     epilog=_epilog(), formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=_version())
    parser.add_argument("--debug", action="store_true",
                        help="show the Python traceback of an internal error (or set WARPSPH_DEBUG=1)")
    sub = parser.add_subparsers(dest="command", required=True, metavar="{validate,run,study}")
    for name in COMMAND_MODULES:
        importlib.import_module(name).add_commands(sub)
    return parser


def _version() -> str:
    from . import __version__

    return f"warpsph {__version__}"


def _one_line(text) -> str:
    return " ".join(str(text).split("\n")).strip()


def _show_warning(debug: bool):
    """Warnings as one line each, ``warpsph: warning: ...``, each text once (the source line
    only with --debug)."""
    seen = set()

    def show(message, category, filename, lineno, file=None, line=None):
        text = _one_line(message)
        if text in seen:
            return
        seen.add(text)
        where = f" ({filename}:{lineno})" if debug else ""
        print(f"warpsph: warning: {text}{where}", file=sys.stderr)
    return show


def init_warp_quietly() -> None:
    """``wp.init()`` without the CUDA-driver line Warp prints on a machine with no GPU (the CPU
    needs no driver; asking for a cuda device there is answered by our own message). Warp
    writes it from C to file descriptor 2, so the descriptor is caught around the call and the
    other lines, if any, are passed on."""
    import warp as wp

    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except OSError:  # no descriptor 2 to catch
        wp.init()
        return
    with tempfile.TemporaryFile() as caught:
        os.dup2(caught.fileno(), 2)
        try:
            wp.init()
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            caught.seek(0)
            text = caught.read().decode("utf-8", errors="replace")
    kept = [line for line in text.splitlines() if _CUDA_DRIVER_LINE not in line]
    if kept:
        print("\n".join(kept), file=sys.stderr)


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv or os.environ.get("WARPSPH_DEBUG", "") not in ("", "0")
    argv = [a for a in argv if a != "--debug"]
    args = build_parser().parse_args(argv)
    with warnings.catch_warnings():
        warnings.showwarning = _show_warning(debug)
        try:
            init_warp_quietly()
            from .runner.interrupt import sigterm_as_ctrl_c

            with sigterm_as_ctrl_c():
                return int(args.func(args) or 0)
        except ParameterError as exc:
            print(f"warpsph: error: {_one_line(exc)}", file=sys.stderr)
            return 2
        except (FileNotFoundError, FileExistsError, IsADirectoryError, NotADirectoryError, PermissionError) as exc:
            text = f"{exc.strerror}: {exc.filename}" if exc.filename and exc.strerror else exc
            print(f"warpsph: error: {_one_line(text)}", file=sys.stderr)
            return 2
        except MemoryError as exc:
            print(f"warpsph: error: out of memory ({_one_line(exc) or 'no detail'}): use a coarser resolution",
                  file=sys.stderr)
            return 2
        except (InstabilityError, CapacityError) as exc:
            print(f"warpsph: unstable: {_one_line(exc)}", file=sys.stderr)
            return 3
        except KeyboardInterrupt:
            print("warpsph: interrupted; outputs written so far are kept", file=sys.stderr)
            return 130
        except Exception as exc:
            if debug:
                traceback.print_exc()
            print(f"warpsph: internal error: {type(exc).__name__}: {_one_line(exc)}"
                  + ("" if debug else "; rerun with --debug (or WARPSPH_DEBUG=1) for the traceback"), file=sys.stderr)
            return 4


if __name__ == "__main__":
    sys.exit(main())
