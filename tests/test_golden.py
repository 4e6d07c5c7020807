"""Every bundled scenario gives the results stored in tests/golden/ (1e-12 relative).

The stored files were written before the last restructuring; a change meant to
change results regenerates them (``scripts/update_golden.py``) and says so in
the CHANGELOG. The comparison itself is checked to catch a difference.
"""

from __future__ import annotations

import json

import pytest
from conftest import load_script


@pytest.fixture(scope="module")
def golden(repo_root):
    return load_script(repo_root, "update_golden"), load_script(repo_root, "compare_results")


@pytest.mark.parametrize("name", ["cartesian_axis", "kr210_spot_welding", "welding_cell"])
def test_results_equal_the_golden_files(repo_root, golden, name):
    update, compare = golden
    stored = json.loads((repo_root / "tests" / "golden" / f"{name}.json").read_text())
    now = json.loads(json.dumps(update.results(name)))
    diff = compare.differences(stored, now, 1e-12)
    assert not diff, diff[:10]


def test_the_comparison_sees_a_difference(golden):
    _, compare = golden
    a = {"x": [1.0, 2.0], "s": "a", "n": {"y": 0.0}}
    assert compare.differences(a, a, 1e-12) == []
    assert compare.differences(a, {"x": [1.0, 2.0 + 1e-9], "s": "a", "n": {"y": 0.0}}, 1e-12)
    assert compare.differences(a, {"x": [1.0], "s": "a", "n": {"y": 0.0}}, 1e-12)
    assert compare.differences(a, {"x": [1.0, 2.0], "s": "b", "n": {"y": 0.0}}, 1e-12)
    assert compare.differences(a, {"x": [1.0, 2.0], "s": "a", "n": {}}, 1e-12)
