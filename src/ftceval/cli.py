"""Command-line interface: a thin layer over the library API.

Only this module prints or exits. Heavy libraries (numpy, scipy, matplotlib, osqp) are
imported inside the commands, so ``ftceval --help`` starts fast.
"""

from __future__ import annotations

from typing import Annotated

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


EXIT_OK, EXIT_UNEXPECTED, EXIT_INVALID = 0, 1, 2


def _fail_usage(message: str) -> typer.Exit:
    typer.echo(f"ftceval: {message}", err=True)
    return typer.Exit(EXIT_INVALID)


@app.command()
def check(
    paths: Annotated[
        list[str],
        typer.Argument(help="Scenario files, or folders searched recursively for *.yaml / *.yml."),
    ],
) -> None:
    """Validate scenario files without computing anything.

    Prints one line per problem as FILE:LINE:COLUMN: FIELD: MESSAGE (warnings are marked)
    and a summary. Exit code 0 when every file is valid, 2 otherwise.
    """
    from .scenario import ScenarioError, find_scenarios, load_scenario

    try:
        files = find_scenarios(paths)
    except FileNotFoundError as error:
        raise _fail_usage(f"no such file or folder: {error}") from None
    if not files:
        raise _fail_usage("no scenario files found")
    invalid = 0
    for file in files:
        try:
            scenario = load_scenario(file)
        except ScenarioError as error:
            invalid += 1
            for problem in error.problems:
                typer.echo(str(problem))
            continue
        for warning in scenario.warnings:
            typer.echo(warning)
    typer.echo(f"{len(files) - invalid} valid, {invalid} invalid", err=True)
    raise typer.Exit(EXIT_INVALID if invalid else EXIT_OK)


@app.command()
def schema() -> None:
    """Print the JSON Schema of the scenario format.

    Editors complete and check scenario files with it: save it (e.g. as
    scenarios/ftceval.schema.json) and start a scenario with the line
    `# yaml-language-server: $schema=../ftceval.schema.json`.
    """
    import json

    from .scenario import ScenarioSpec

    typer.echo(json.dumps(ScenarioSpec.model_json_schema(), indent=2))
