"""The documentation site and the published JSON Schema of results.json (docs/results.md).

* ``mkdocs build --strict`` succeeds (broken links, pages missing from the nav, API
  directives that name nothing all fail it);
* docs/results_schema.json is what scripts/update_results_schema.py generates from
  :mod:`energy_sim.report.schema`;
* every bundled scenario kind's output validates against the published file (with
  jsonschema, not pydantic), and the same output with a key removed, renamed or added
  does not.

Each scenario runs once, in its own test, so that pytest-xdist spreads them over the
workers. Two kinds run cut-down scenarios that write the same structure as the bundled
ones: the sweep (tests/data/sweep_spot_welding.yaml, six variants; the bundled sweep takes
~12 min) and the calibration (tests/data/calibrate_cell_short.yaml, three values of R2,
~13 s; the bundled one takes ~40 s).
"""

from __future__ import annotations

import copy
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import jsonschema
import pytest
import yaml
from conftest import REPO, load_script

SCHEMA_FILE = REPO / "docs" / "results_schema.json"

#: (scenario file, the file it writes, a key path to delete, a key path to rename);
#: "*" in a path: the first key of that dict. Every bundled kind is here.
RUNS: dict[str, tuple[Path, str, tuple, tuple]] = {
    "calibration": (  # a cut-down calibration (~13 s; the bundled one ~40 s)
        REPO / "tests" / "data" / "calibrate_cell_short.yaml",
        "results.json",
        ("parameters", "*", "std"),
        ("s2",),
    ),
    "cartesian_axis": (
        REPO / "scenarios" / "cartesian_axis.yaml",
        "results.json",
        ("test_T", "trapezoidal", "compare", "reduction_pct"),
        ("L_m",),
    ),
    "kr210_pick_and_place": (  # robot_program, dynamics: forward
        REPO / "scenarios" / "kr210_pick_and_place.yaml",
        "results.json",
        ("tracking", "servo", "damping_ratio"),
        ("energy_J", "E_ac_J"),
    ),
    "kr210_spot_welding": (  # robot_program planned into its takt
        REPO / "scenarios" / "kr210_spot_welding.yaml",
        "results.json",
        ("takt", "plan", "moves", 0, "E_kJ"),
        ("timings_s", "t_c"),
    ),
    "welding_cell": (
        REPO / "scenarios" / "welding_cell.yaml",
        "results.json",
        ("robots", "*", "beta_min"),
        ("cell", "E_ref_kJ"),
    ),
    "sweep": (
        REPO / "tests" / "data" / "sweep_spot_welding.yaml",
        "summary.json",
        ("collected", "*", "quantiles"),
        ("columns", "collected"),
    ),
}


@pytest.fixture(scope="module")
def validator():
    """A validator of the published schema file (which must itself be a valid schema)."""
    schema = json.loads(SCHEMA_FILE.read_text(encoding="utf-8"))
    cls = jsonschema.validators.validator_for(schema)
    cls.check_schema(schema)
    return cls(schema)


def _errors(validator, doc: dict[str, Any]) -> str:
    """The validation errors of ``doc`` in one line each ("" if it is valid)."""
    best = jsonschema.exceptions.best_match(validator.iter_errors(doc))
    if best is None:
        return ""
    where = "/".join(str(p) for p in best.absolute_path)
    return f"at /{where}: {best.message[:300]}"


def _parent(doc: Any, path: tuple) -> tuple[Any, Any]:
    """The container holding the last key of ``path``, and that key ("*": the first key)."""
    node = doc
    keys = []
    for k in path:
        keys.append(next(iter(node)) if k == "*" else k)
        if len(keys) < len(path):
            node = node[keys[-1]]
    return node, keys[-1]


def test_the_strict_docs_build_succeeds(tmp_path):
    site, config = tmp_path / "site", REPO / "mkdocs.yml"
    proc = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-q", "-f", config, "-d", site],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    api = (site / "api" / "schema" / "index.html").read_text(encoding="utf-8")
    assert "WeldingCellResults" in api and "Grid energy over the cycle per strategy" in api
    assert "load_scenario" in (site / "api" / "scenario" / "index.html").read_text("utf-8")
    assert (site / "results_schema.json").read_bytes() == SCHEMA_FILE.read_bytes()


def test_every_docs_page_is_in_the_nav():
    """The strict build warns about a page missing from the nav; this names it."""
    nav = json.dumps(yaml.safe_load((REPO / "mkdocs.yml").read_text(encoding="utf-8"))["nav"])
    pages = sorted(p.relative_to(REPO / "docs").as_posix() for p in (REPO / "docs").rglob("*.md"))
    missing = [p for p in pages if f'"{p}"' not in nav]
    assert not missing, f"docs pages not in mkdocs.yml's nav: {missing}"


def test_the_schema_file_is_up_to_date():
    script = load_script(REPO, "update_results_schema")
    assert SCHEMA_FILE.read_text(encoding="utf-8") == script.render(), (
        "docs/results_schema.json is stale: run python scripts/update_results_schema.py"
    )


def test_every_bundled_kind_is_run_here():
    """Each kind of the bundled scenarios (and of the schema) has a run below."""
    bundled = {
        yaml.safe_load(p.read_text(encoding="utf-8"))["kind"]
        for p in (REPO / "scenarios").glob("*.yaml")
    }
    run = {yaml.safe_load(path.read_text(encoding="utf-8"))["kind"] for path, *_ in RUNS.values()}
    schema = json.loads(SCHEMA_FILE.read_text(encoding="utf-8"))
    kinds = set(schema["properties"]["kind"]["enum"])
    assert bundled == run == kinds


@pytest.mark.parametrize("name", list(RUNS))
def test_bundled_results_validate_and_broken_ones_do_not(name, validator, tmp_path):
    from energy_sim.cli import main

    scenario, filename, removed, renamed = RUNS[name]
    out = tmp_path / "out"
    assert main([str(scenario), "--out", str(out), "--quiet"]) == 0
    doc = json.loads((out / filename).read_text(encoding="utf-8"))
    assert _errors(validator, doc) == "", f"{name}: {filename} does not validate"
    golden = REPO / "tests" / "golden" / f"{name}.json"
    if golden.is_file():  # the command line's numbers = the Python API's (test_golden)
        compare = load_script(REPO, "compare_results")
        stored = json.loads(golden.read_text(encoding="utf-8"))
        assert not compare.differences(stored, doc, 1e-12), name

    broken = copy.deepcopy(doc)  # a key removed
    parent, key = _parent(broken, removed)
    del parent[key]
    assert "required property" in _errors(validator, broken), removed

    broken = copy.deepcopy(doc)  # a key renamed
    parent, key = _parent(broken, renamed)
    parent[f"{key}_renamed"] = parent.pop(key)
    assert _errors(validator, broken), renamed

    broken = copy.deepcopy(doc)  # an unknown key at the top
    broken["unknown_key"] = 1.0
    assert _errors(validator, broken)

    broken = copy.deepcopy(doc)  # a number written as text
    parent, key = _parent(broken, (*removed[:-1], "*"))
    first = next(k for k, v in parent.items() if isinstance(v, float))
    parent[first] = str(parent[first])
    assert _errors(validator, broken), (removed, first)


def test_a_results_file_of_another_kind_or_none_fails(validator):
    assert "'kind' is a required property" in _errors(validator, {"scenario": "x"})
    assert "is not one of" in _errors(validator, {"scenario": "x", "kind": "welding"})
