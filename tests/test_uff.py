"""Tests of the UFF type-58 writer/reader for measured FRF sets."""
import numpy as np
import pytest

import pyuff

from cfs_support.uff import read_frf_uff, write_frf_uff

INS = ["vc1", "vc2", "pm1"]
OUTS = ["acc1", "acc2"]


@pytest.fixture
def frf():
    rng = np.random.default_rng(42)
    w = 2 * np.pi * np.arange(9, 60) / 40.96
    H = rng.standard_normal((w.size, 2, 3)) + 1j * rng.standard_normal((w.size, 2, 3))
    return w, H


def test_round_trip_binary_exact(tmp_path, frf):
    w, H = frf
    p = write_frf_uff(tmp_path / "a.uff", w, H, INS, OUTS,
                      input_quantities=["force", "force", "displacement"])
    w2, H2, i2, o2 = read_frf_uff(p)
    assert i2 == INS and o2 == OUTS
    assert np.allclose(w2, w, rtol=1e-15, atol=0)
    assert np.array_equal(H2, H)


def test_round_trip_ascii(tmp_path, frf):
    w, H = frf
    p = write_frf_uff(tmp_path / "a.uff", w, H, INS, OUTS, binary=False)
    w2, H2, i2, o2 = read_frf_uff(p)
    assert (i2, o2) == (INS, OUTS)
    assert np.allclose(w2, w, rtol=1e-5)
    assert np.allclose(H2, H, rtol=1e-10, atol=1e-10)


def test_records_carry_metadata(tmp_path, frf):
    w, H = frf
    p = write_frf_uff(tmp_path / "a.uff", w, H, INS, OUTS,
                      input_nodes=[(11, 1), (12, 1), (31, 1)],
                      output_nodes=[(21, 1), (31, 1)],
                      input_quantities=["force", "force", "displacement"])
    sets = pyuff.UFF(str(p)).read_sets()
    assert len(sets) == 6                       # one record per channel pair
    rec = {(s["rsp_ent_name"].strip(), s["ref_ent_name"].strip()): s for s in sets}
    s = rec[("acc2", "pm1")]
    assert s["type"] == 58 and s["func_type"] == 4
    assert (s["rsp_node"], s["rsp_dir"], s["ref_node"], s["ref_dir"]) == (31, 1, 31, 1)
    assert s["abscissa_spec_data_type"] == 18
    assert s["ordinate_spec_data_type"] == 12 and s["orddenom_spec_data_type"] == 8
    assert rec[("acc1", "vc1")]["orddenom_spec_data_type"] == 13
    assert np.allclose(s["x"], w / (2 * np.pi))
    assert np.array_equal(s["data"], H[:, 1, 2])


def _write_sets(path, sets):
    uf = pyuff.UFF(str(path))
    uf.write_sets(sets, mode="add")


def _record(w_hz, data, rsp, ref, func_type=4):
    return {"type": 58, "binary": 1, "func_type": func_type, "rsp_node": 1, "rsp_dir": 1,
            "ref_node": 2, "ref_dir": 1, "rsp_ent_name": rsp, "ref_ent_name": ref,
            "x": w_hz, "data": data, "abscissa_spacing": 0,
            "ordinate_spec_data_type": 12, "orddenom_spec_data_type": 13}


def test_missing_pair_raises(tmp_path):
    f = np.linspace(1, 5, 10)
    d = np.ones(10, complex)
    p = tmp_path / "m.uff"
    _write_sets(p, [_record(f, d, "a1", "u1"), _record(f, d, "a2", "u1"), _record(f, d, "a1", "u2")])
    with pytest.raises(ValueError, match="lacks the channel pair.*a2/u2"):
        read_frf_uff(p)


def test_duplicate_pair_raises(tmp_path):
    f = np.linspace(1, 5, 10)
    d = np.ones(10, complex)
    p = tmp_path / "d.uff"
    _write_sets(p, [_record(f, d, "a1", "u1"), _record(f, d, "a1", "u1")])
    with pytest.raises(ValueError, match="appears twice"):
        read_frf_uff(p)


def test_different_grids_raise(tmp_path):
    f = np.linspace(1, 5, 10)
    d = np.ones(10, complex)
    p = tmp_path / "g.uff"
    _write_sets(p, [_record(f, d, "a1", "u1"), _record(f * 1.001, d, "a2", "u1")])
    with pytest.raises(ValueError, match="frequency grid different"):
        read_frf_uff(p)
    p2 = tmp_path / "g2.uff"
    _write_sets(p2, [_record(f, d, "a1", "u1"), _record(f[:8], d[:8], "a2", "u1")])
    with pytest.raises(ValueError, match="has 8 frequencies"):
        read_frf_uff(p2)


def test_wrong_record_type_raises(tmp_path):
    f = np.linspace(1, 5, 10)
    d = np.ones(10, complex)
    p = tmp_path / "t.uff"
    _write_sets(p, [_record(f, d, "a1", "u1", func_type=1)])     # a time response
    with pytest.raises(ValueError, match="function type 1, expected 4"):
        read_frf_uff(p)
    p2 = tmp_path / "n.uff"
    _write_sets(p2, [{"type": 15, "node_nums": [1, 2], "def_cs": [0, 0], "disp_cs": [0, 0],
                      "color": [1, 1], "x": [0.0, 1.0], "y": [0.0, 0.0], "z": [0.0, 0.0]}])
    with pytest.raises(ValueError, match="UFF type 15, expected type 58"):
        read_frf_uff(p2)


def test_missing_file_raises(tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        read_frf_uff(tmp_path / "none.uff")


def test_writer_input_errors(tmp_path, frf):
    w, H = frf
    with pytest.raises(ValueError, match="1 output names given but H has 2 outputs"):
        write_frf_uff(tmp_path / "x.uff", w, H, INS, ["acc1"])
    with pytest.raises(ValueError, match="1-10 characters"):
        write_frf_uff(tmp_path / "x.uff", w, H, ["voice coil 1", "b", "c"], OUTS)
    with pytest.raises(ValueError, match="not unique"):
        write_frf_uff(tmp_path / "x.uff", w, H, ["a", "a", "c"], OUTS)
    with pytest.raises(ValueError, match="strictly increasing"):
        write_frf_uff(tmp_path / "x.uff", w[::-1], H, INS, OUTS)
    with pytest.raises(ValueError, match="NaN"):
        Hn = H.copy()
        Hn[0, 0, 0] = np.nan
        write_frf_uff(tmp_path / "x.uff", w, Hn, INS, OUTS)
    with pytest.raises(ValueError, match="unknown quantity"):
        write_frf_uff(tmp_path / "x.uff", w, H, INS, OUTS, input_quantities=["force", "volt", "force"])
    with pytest.raises(ValueError, match="direction"):
        write_frf_uff(tmp_path / "x.uff", w, H, INS, OUTS, input_nodes=[(1, 9), (2, 1), (3, 1)])
    with pytest.raises(ValueError, match="frequencies but the frequency grid"):
        write_frf_uff(tmp_path / "x.uff", w[:-1], H, INS, OUTS)
