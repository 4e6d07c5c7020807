"""Issue 15, deliver 4: every numeric key has a documented range, and it is enforced.

docs/limits.md is generated from :mod:`energy_sim.scenario.limits`; these
tests keep it current, require a range for every numeric key of every kind,
and put a value just outside each documented bound into each bundled
scenario: it must be refused in one line naming the key.
"""

from __future__ import annotations

import copy
import math
import re
from pathlib import Path
from typing import Any

import pytest
import yaml
from conftest import load_script

from energy_sim.exceptions import ScenarioError
from energy_sim.scenario import load_scenario, schemas
from energy_sim.scenario.base import MAX_SCENARIO_BYTES, _pattern
from energy_sim.scenario.limits import MAX_MAGNITUDE, KeyLimit, key_limits

REPO = Path(__file__).resolve().parent.parent
BUNDLED = sorted((REPO / "scenarios").glob("*.yaml"))


def test_the_limits_page_is_current(repo_root):
    tool = load_script(repo_root, "update_limits_doc")
    assert tool.main(["--check"]) == 0, "run python scripts/update_limits_doc.py"
    text = (repo_root / "docs" / "limits.md").read_text()
    assert f"at most {MAX_SCENARIO_BYTES:,} bytes" in text and "±1e15" in text


@pytest.mark.parametrize("kind", list(schemas()))
def test_every_numeric_key_has_a_documented_range(kind):
    keys = key_limits(schemas()[kind])
    assert len(keys) > 15
    missing = [k.key for k in keys if not k.rule]
    assert missing == [], f"{kind}: numeric keys without a documented range: {missing}"
    for k in keys:  # a range that says something: a bound on each side
        assert k.low is not None and k.high is not None, k
        assert k.low < k.high and math.isfinite(k.low), k
        assert not math.isinf(k.high) or k.high > 0, k


def _paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    out = []
    if isinstance(node, dict):
        for k, v in node.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += _paths(v, (*prefix, i))
    elif isinstance(node, int | float) and not isinstance(node, bool):
        out.append(prefix)
    return out


def _get(node, path):
    for p in path:
        node = node[p]
    return node


def _outside(k: KeyLimit, current: float) -> list[float]:
    """Values just outside the documented bounds (ints: the next integer)."""
    integer = isinstance(current, int)
    out = []
    if k.low_open:
        out.append(k.low)
    else:
        out.append(k.low - 1 if integer else k.low - max(abs(k.low) * 1e-6, 1e-12))
    if not math.isinf(k.high):
        if k.high_open:
            out.append(k.high)
        else:
            out.append(k.high + 1 if integer else k.high + max(abs(k.high) * 1e-6, 1e-12))
    return out


@pytest.mark.parametrize("scenario", BUNDLED, ids=lambda p: p.stem)
def test_each_documented_bound_is_refused_just_outside(scenario, tmp_path):
    raw = yaml.safe_load(scenario.read_text(encoding="utf-8"))
    raw.pop("definitions", None)
    if isinstance(raw.get("model"), str):
        raw["model"] = str((scenario.parent / raw["model"]).resolve())
    keys = key_limits(schemas()[raw["kind"]])
    patterns = [(re.compile(_pattern(k.key)), k) for k in keys]
    shapes, checked = set(), 0
    for path in _paths(raw):
        plain = ".".join(str(p) for p in path)
        match = next((k for rx, k in patterns if rx.fullmatch(plain)), None)
        assert match is not None, f"{scenario.name}: {plain} has no documented range"
        if match.key in shapes:  # one instance of each documented key
            continue
        shapes.add(match.key)
        for value in _outside(match, _get(raw, path)):
            data = copy.deepcopy(raw)
            _get(data, path[:-1])[path[-1]] = value
            file = tmp_path / f"{checked}.yaml"
            file.write_text(yaml.safe_dump(data), encoding="utf-8")
            with pytest.raises(ScenarioError) as info:
                load_scenario(file)
            message = str(info.value)
            assert "\n" not in message and str(file) in message
            leaf = str(path[-1]) if not isinstance(path[-1], int) else str(path[-2])
            assert leaf in message, (plain, value, message)
            checked += 1
    assert checked >= len(shapes)


def test_the_magnitude_backstop_names_the_keys_range(tmp_path, repo_root):
    data = yaml.safe_load((repo_root / "scenarios" / "cartesian_axis.yaml").read_text())
    data["model"] = str(repo_root / "mjcf" / "cartesian_axis" / "scene.xml")
    data["test_T"]["T_range_s"] = [0.7, 10**400]  # an integer beyond float range
    file = tmp_path / "big.yaml"
    file.write_text(yaml.safe_dump(data))
    with pytest.raises(ScenarioError, match=r"test_T\.T_range_s\[1\] = 1000.*: must be in "):
        load_scenario(file)
    assert MAX_MAGNITUDE == 1e15
