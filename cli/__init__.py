"""The ``trispec-process`` command line: one thin click module per command.

``run`` (:mod:`trispec.cli.run`), ``simulate`` (:mod:`trispec.cli.simulate`), ``model``
(:mod:`trispec.cli.model`), ``invert`` (:mod:`trispec.cli.invert`) and ``spectra``
(:mod:`trispec.cli.spectra`).  The group
loads a command's module only when that command runs (or shows its own help), and
each command imports the library it wraps inside its body, so
``trispec-process --help`` starts at once (click's lazy-loading pattern).
"""

from __future__ import annotations

import importlib
import os
import sys

import click

from .. import __version__

#: command -> (module:attribute, the short help shown by ``trispec-process --help``).
#: Each short help is one whole sentence that fits the command list of an 80-column
#: terminal (at most 66 characters), so click never wraps or cuts it.
COMMANDS = {
    "run": ("trispec.cli.run:run",
            "Process a raw campaign into OUT: curves, CSVs, maps, report."),
    "simulate": ("trispec.cli.simulate:simulate",
                 "Write a simulated raw campaign and its ground truth."),
    "model": ("trispec.cli.model:model",
              "Run the thesis friction model (contact, Stribeck, traction)."),
    "invert": ("trispec.cli.invert:invert",
               "Invert the friction model for the layer behind a curve TSV."),
    "spectra": ("trispec.cli.spectra:spectra",
                "Spectral-camera friction: train a model, predict along the track."),
}


class LazyGroup(click.Group):
    """A group whose commands are imported when used (``COMMANDS``)."""

    def list_commands(self, ctx):
        """Names of the commands, in ``COMMANDS`` order (nothing imported)."""
        return list(COMMANDS)

    def get_command(self, ctx, name):
        """Import and return the command ``name`` (None if there is none)."""
        if name not in COMMANDS:
            return None
        module, attr = COMMANDS[name][0].split(":")
        return getattr(importlib.import_module(module), attr)

    def invoke(self, ctx):
        """Run the command; the last line of defence against tracebacks.

        A command handles the errors it knows (with their own exit codes).  What still
        escapes ends here in one line and a documented exit code: an OSError (OUT
        read-only, disk full, a name too long) names the file, exit 2; Ctrl-C exits 130;
        any other exception is said in one bounded line, exit 2 (``TRISPEC_DEBUG=1``
        shows the traceback instead, for a bug report).
        """
        try:
            return super().invoke(ctx)
        except (click.exceptions.Exit, click.ClickException, click.Abort, SystemExit):
            raise
        except KeyboardInterrupt:
            click.echo("interrupted (files already finished are kept; nothing is "
                       "half-written)", err=True)
            sys.exit(130)
        except OSError as exc:
            if os.environ.get("TRISPEC_DEBUG"):
                raise
            where = f"{exc.filename}: " if exc.filename else ""
            click.echo(f"error: {where}{exc.strerror or exc}", err=True)
            sys.exit(2)
        except Exception as exc:  # noqa: BLE001 - see the docstring
            if os.environ.get("TRISPEC_DEBUG"):
                raise
            text = " ".join(str(exc).split()) or type(exc).__name__
            if len(text) > 500:
                text = text[:500] + " ..."
            click.echo(f"error: {text} ({type(exc).__name__}; TRISPEC_DEBUG=1 shows "
                       "where)", err=True)
            sys.exit(2)

    def format_commands(self, ctx, formatter):
        """The command list of ``--help`` from the short helps, importing nothing."""
        rows = [(name, help_) for name, (_, help_) in COMMANDS.items()]
        with formatter.section("Commands"):
            formatter.write_dl(rows)


@click.group(cls=LazyGroup)
@click.version_option(__version__, prog_name="trispec-process")
def cli():
    """Process TriSpec tribometer campaigns into checked traction curves."""


def main():
    """Console-script entry point."""
    cli()
