"""Command-line interface: a thin layer over the library API.

Only this module prints or exits. Heavy libraries (numpy, scipy, matplotlib, osqp) are
imported inside the commands, so ``ftceval --help`` starts fast.
"""

from __future__ import annotations

import typer

from . import __version__

app = typer.Typer(
    name="ftceval",
    help=(
        "Prove whether an MPC-controlled LPV plant with faulty actuators can still reach its "
        "target in time (viability kernels and capture basins on zonotopes)."
    ),
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"ftceval {__version__}")
        raise typer.Exit()


@app.callback()
def main(
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="Print the version and exit."
    ),
) -> None:
    """ftceval: actuator fault-tolerance evaluation with viability theory."""
