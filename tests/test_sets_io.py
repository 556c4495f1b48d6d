"""Sets as JSON (ftceval.sets.io) and ``assess --sets-out``: exact round trips, members kept."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from typer.testing import CliRunner

from ftceval.cli import app
from ftceval.report.sets_export import sets_document
from ftceval.scenario import load_text
from ftceval.sets import ConstrainedZonotope, Zonotope, point_membership
from ftceval.sets.io import set_document, set_from_document, set_from_json, set_to_json

from .strategies import at_most, sample_points, zonotopes

ROOT = Path(__file__).resolve().parent.parent
DOUBLE_INTEGRATOR = ROOT / "scenarios" / "examples" / "double-integrator.yaml"
runner = CliRunner()
# any binary64 in range: full mantissas, subnormals, signed zeros
exact = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, allow_infinity=False)


@st.composite
def constrained_zonotopes(draw: st.DrawFn) -> tuple[ConstrainedZonotope, np.ndarray]:
    """A non-empty CZ and one of its points: ``b = A xi0`` for a factor ``xi0`` in the box."""
    n, g, r = draw(st.integers(1, 3)), draw(st.integers(1, 5)), draw(st.integers(0, 3))
    center = draw(arrays(np.float64, (n,), elements=exact))
    generators = draw(arrays(np.float64, (n, g), elements=st.floats(-5, 5)))
    a = draw(arrays(np.float64, (r, g), elements=st.floats(-5, 5)))
    xi0 = draw(arrays(np.float64, (g,), elements=st.floats(-1, 1)))
    return ConstrainedZonotope(center, generators, a, a @ xi0), center + generators @ xi0


def _same(first: Any, second: Any) -> None:
    assert type(first) is type(second)
    for name in ("center", "generators", "A", "b"):
        if hasattr(first, name):
            np.testing.assert_array_equal(getattr(first, name), getattr(second, name))
            assert getattr(first, name).shape == getattr(second, name).shape


@given(zonotopes(max_generators=5), st.integers(0, 2**16))
@at_most(60)
def test_zonotopes_round_trip_exactly_and_keep_every_sampled_member(z: Zonotope, seed: int) -> None:
    back = set_from_json(set_to_json(z))
    _same(z, back)
    assert isinstance(back, Zonotope)
    for point in sample_points(z, 6, seed):
        assert point_membership(back, point).status != "outside"
    far = z.center + 1.0 + 2 * np.abs(z.generators).sum(axis=1)
    assert point_membership(back, far).status != "inside"


@given(constrained_zonotopes(), st.integers(0, 2**16))
@at_most(40)
def test_constrained_zonotopes_round_trip_exactly_and_keep_their_members(
    drawn: tuple[ConstrainedZonotope, np.ndarray], seed: int
) -> None:
    cz, member = drawn
    back = set_from_json(set_to_json(cz))
    _same(cz, back)
    assert isinstance(back, ConstrainedZonotope)
    assert back.membership(member).status != "outside"
    probes = member + np.random.default_rng(seed).normal(size=(4, cz.dim))
    for probe in probes:  # same data, same certified LP answer
        assert back.membership(probe).status == cz.membership(probe).status


def test_empty_generators_and_constraints_round_trip() -> None:
    point = Zonotope([1.0 / 3.0, -0.0])
    assert set_document(point)["generators"] == [[], []]
    _same(point, set_from_json(set_to_json(point)))
    plain = ConstrainedZonotope([0.1, 0.2], [[1.0, 0.5], [0.0, 2.0]])
    assert set_document(plain)["A"] == [] and set_document(plain)["b"] == []
    _same(plain, set_from_json(set_to_json(plain)))
    empty = ConstrainedZonotope.empty(2)
    _same(empty, set_from_json(set_to_json(empty)))


@pytest.mark.parametrize(
    "document",
    [
        {"type": "ball", "center": [0.0]},
        {"type": "zonotope", "center": [0.0, 1.0], "generators": [[1.0]]},
        {"type": "zonotope", "center": [0.0, 1.0], "generators": [[1.0], [1.0, 2.0]]},
        {"type": "constrained_zonotope", "center": [0.0], "generators": [[1.0]]},
        {
            "type": "constrained_zonotope",
            "center": [0.0],
            "generators": [[1.0]],
            "A": [[1.0]],
            "b": [],
        },
    ],
)
def test_malformed_sets_are_refused(document: dict[str, Any]) -> None:
    with pytest.raises(ValueError):
        set_from_document(document)


def test_non_finite_numbers_are_refused_both_ways() -> None:
    with pytest.raises(ValueError):
        set_from_json('{"type": "zonotope", "center": [NaN], "generators": [[]]}')
    with pytest.raises(ValueError):
        set_from_document({"type": "zonotope", "center": [float("inf")], "generators": [[]]})


def test_assess_sets_out_writes_every_case_and_the_basins_agree_with_the_bounds(
    tmp_path: Path,
) -> None:
    folder = tmp_path / "sets"
    result = runner.invoke(
        app, ["assess", str(DOUBLE_INTEGRATOR), "-f", "json", "--sets-out", str(folder)]
    )
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)["scenarios"][0]
    (written,) = folder.iterdir()
    document = json.loads(written.read_text(), parse_constant=lambda name: pytest.fail(name))
    assert (document["format"], document["version"]) == ("ftceval-sets", 1)
    assert [e["case"] for e in document["cases"]] == [c["case"] for c in report["cases"]]
    start = np.array([4.0, 0.0])  # the file's initial point
    for entry, case in zip(document["cases"], report["cases"], strict=True):
        basins = [None if b is None else set_from_document(b) for b in entry["basins"]]
        assert len(basins) == case["max_steps"] + 1
        bound = case["capture_steps"]
        if bound["lower_bound_kind"] == "basin":  # C_k misses the start below the bound
            for k in range(min(bound["lower_bound"], len(basins))):
                basin = basins[k]
                assert basin is None or basin.membership(start).status == "outside"
            if bound["lower_bound"] < len(basins):
                found = basins[bound["lower_bound"]]
                assert found is not None and found.membership(start).status != "outside"


def test_sets_out_into_an_unwritable_place_is_a_usage_error(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    result = runner.invoke(
        app, ["assess", str(DOUBLE_INTEGRATOR), "--sets-out", str(blocker / "sets")]
    )
    assert result.exit_code == 2
    assert "--sets-out" in result.output


def test_constrained_basins_are_exported_with_their_constraints() -> None:
    text = DOUBLE_INTEGRATOR.read_text()
    assert "analysis: {sets: constrained}" in text  # the file's own setting
    scenario = load_text(text)
    document = json.loads(json.dumps(sets_document(scenario), allow_nan=False))
    assert document["representation"] == "constrained"
    healthy = document["cases"][0]
    assert healthy["kernel"]["type"] == "constrained_zonotope"
    basins = [set_from_document(b) for b in healthy["basins"]]
    assert all(isinstance(b, ConstrainedZonotope) for b in basins)
    assert any(b.A.shape[0] > 0 for b in basins)  # intersections kept as rows
    start = np.array([4.0, 0.0])
    # LTI: exact basins; the healthy case needs exactly 4 steps (upper bound 4 by a witness)
    assert [b.membership(start).status for b in basins[:5]] == ["outside"] * 4 + ["inside"]
