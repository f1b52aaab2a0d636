"""Tests of cfs_support.truth.parameters: the truth simulators' parameter-file JSON I/O."""
import json

import pytest

from cfs_support.truth import parameters
from cfs_support.truth.parameters import load_parameter_file, resolve_parameters, save_parameter_file


def test_parameter_file_and_resolver(tmp_path):
    f = tmp_path / "p.json"
    f.write_text(json.dumps({"a": 1, "b": 2}))
    assert load_parameter_file(f, ("a", "b"), "demo") == {"a": 1, "b": 2}
    with pytest.raises(ValueError, match="demo parameter file .* lacks the 'c' entry"):
        load_parameter_file(f, ("a", "c"), "demo")
    with pytest.raises(ValueError, match="does not exist"):
        load_parameter_file(tmp_path / "missing.json", (), "demo")
    cache, calls = {}, []

    def loader():
        calls.append(1)
        return {"x": 1}
    assert resolve_parameters(None, cache, loader, "demo") is resolve_parameters(None, cache, loader, "demo")
    assert len(calls) == 1
    own = {"y": 2}
    assert resolve_parameters(own, cache, loader, "demo") is own
    with pytest.raises(TypeError, match="params must be a demo parameter dict"):
        resolve_parameters([1], cache, loader, "demo")


def test_save_parameter_file_round_trip(tmp_path):
    p = {"b": [1.0, 2.5], "a": {"note": "x"}}
    out = save_parameter_file(p, tmp_path / "sub" / "p.json")
    assert out.read_text().endswith("\n") and out.read_text().index('"a"') < out.read_text().index('"b"')
    assert load_parameter_file(out, ("a", "b"), "demo") == p


def test_data_dir_holds_the_committed_parameter_files():
    """The default files of both simulators are found from the subpackage's location."""
    for name, what in (("cfs_truth.json", "truth"), ("str2_truth.json", "Str2")):
        p = parameters.DATA_DIR / name
        assert p.exists(), f"{p} missing"
        assert isinstance(load_parameter_file(p, (), what), dict)


def test_save_is_byte_stable(tmp_path):
    """Writing what was read gives the committed file byte for byte (make_data relies on it)."""
    src = parameters.DATA_DIR / "cfs_truth.json"
    out = save_parameter_file(load_parameter_file(src, (), "truth"), tmp_path / "c.json")
    assert out.read_bytes() == src.read_bytes()
