"""The ``exodrake`` command line: argument parsing and dispatch only.

Each command has a module here, ``exodrake.cli.<command>``, with
``add_arguments(parser)`` and ``run_from_args(args) -> int`` that hand typed values
to the stage's ``run()`` (:mod:`exodrake.stages`); the shared argument types are
:mod:`exodrake.cli.arguments`.  This module wires them together, turns bad input
into exit status 2 with a message that names the option, the value and what is
allowed, and leaves the physics alone: the edge of the pipeline.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import signal
import sys
import threading

from exodrake.machine.geometry import GeometryError
from exodrake.machine.kinematics import AssemblyError
from exodrake.outputs import (Terminated, Termination, UsageError, check_output_dir,
                              overwrite_allowed)
from exodrake.reporting.progress import drake_log_to, progress_to

#: subcommand -> (module in exodrake.cli, one-line help)
COMMANDS = {
    "kinematics": ("kinematics", "closed-form and Drake kinematics, frame fixed"),
    "sdf": ("sdf", "write the SDFormat models in sdf/ from a geometry file"),
    "dynamics": ("dynamics", "crank torque and every joint force for a patient, frame fixed, "
                             "checked by independent routes"),
    "bench": ("bench", "cost benchmarks: `bench dynamics` (inverse dynamics), `bench walk`"),
    "walk": ("walk", "walking on the floor: contact, friction, joint loads, animation"),
    "report": ("report", "one self-contained HTML report for one patient, ending with its "
                         "verdict against the safety limits; it exits 0 once written "
                         "whatever the verdict: `exodrake check` is the gate"),
    "check": ("check", "judge reports against safety limits: exit 0 on PASS or PASS-THIN, 1 "
                       "on FAIL or INCOMPLETE (something the limits cover was not computed)"),
    "sweep": ("sweep", "a report per patient mass and an index of peak loads against mass"),
    "nightly": ("nightly", "regression scenarios against the committed baselines"),
    "export": ("export", "`export opensim`: the machine, its motion and a run's loads in "
                         "OpenSim's formats"),
    "design": ("design", "a leg geometry fitted to a patient's height (sprung or rigid "
                         "ankle): its figures against the targets, the synthesis's front and "
                         "a comparison with the reference"),
    "study": ("study", "a parameter study (grid, one at a time, Monte Carlo, Latin "
                       "hypercube) of report scenarios on dask.distributed"),
}


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse's own errors also exit 2
        self.print_usage(sys.stderr)
        self.exit(2, f"exodrake: error: {message}\n")


#: What ``exodrake --help`` opens with.
DESCRIPTION = ("Dynamics and joint reaction forces of a single-motor linkage exoskeleton leg "
               "for gait rehabilitation, computed with Drake and checked by independent "
               "routes; reports judged against safety limits.  `exodrake COMMAND --help` "
               "gives a command's options.")


def version_text() -> str:
    """``exodrake --version``: exodrake's version and the Drake it runs on."""
    from exodrake.provenance import distribution_version, exodrake_version

    return f"exodrake {exodrake_version()} (Drake {distribution_version('drake')})"


def get_argument_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser; only ``command``'s module is imported (all of them if None), so
    one command's start-up does not pay for, or depend on, every other pipeline."""
    parser = _Parser(prog="exodrake", description=DESCRIPTION)
    parser.add_argument("--version", action="version", version=version_text())
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name, (module, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        if command is None or name == command:
            mod = importlib.import_module(f"exodrake.cli.{module}")
            mod.add_arguments(p)
            if _has_option(p, "--out"):
                p.add_argument("--overwrite", action="store_true",
                               help="replace the --out folder even if it holds files "
                                    "exodrake did not write (they are deleted); without it "
                                    "such a folder is refused")
            p.add_argument("--verbose", action="store_true",
                           help="also show Drake's own log lines (hidden by default: notes "
                                "about Drake features the models do not use)")
            p.set_defaults(_module=mod)
    return parser


def _has_option(parser: argparse.ArgumentParser, option: str) -> bool:
    # argparse keeps its option table private; reading it spares every pipeline
    # from declaring --overwrite itself.
    return option in parser._option_string_actions


def _raise_terminated(signum, frame):
    Termination.requested = True
    raise Terminated(signum)


@contextlib.contextmanager
def _sigterm_as_interrupt():
    """SIGTERM unwinds like SIGINT (temporary folders removed); the previous
    handler is restored after the command (main() is also called in-process)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    Termination.requested = False
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["--version"]:  # without importing every command
        print(version_text())
        return 0
    command = next((a for a in argv if not a.startswith("-")), None)
    parser = get_argument_parser(command if command in COMMANDS else None)
    args = parser.parse_args(argv)
    overwrite = bool(getattr(args, "overwrite", False))
    try:
        with _sigterm_as_interrupt(), overwrite_allowed(overwrite), progress_to(sys.stderr), \
                drake_log_to(sys.stderr, verbose=bool(getattr(args, "verbose", False))):
            # Refuse a bad --out before any work is spent (checked again on writing).
            if getattr(args, "out", None) is not None:
                check_output_dir(args.out)
            return int(args._module.run_from_args(args) or 0)
    except (UsageError, GeometryError, AssemblyError) as e:
        print(f"exodrake {args.command}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"exodrake {args.command}: interrupted; nothing was written", file=sys.stderr)
        return 130
    except BaseException:
        if not Termination.requested:
            raise
        print(f"exodrake {args.command}: terminated; nothing was written", file=sys.stderr)
        return 143

