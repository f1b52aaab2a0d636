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


def _two_dof_receptance(w):
    """Receptance of a 2-DOF spring-mass chain (k = 400, 200 N/m, m = 1 kg) with modal damping 2 %."""
    K = np.array([[600.0, -200.0], [-200.0, 200.0]])
    lam, V = np.linalg.eigh(K)
    f = np.sqrt(lam)
    den = f[None, :] ** 2 - w[:, None] ** 2 + 2j * 0.02 * f[None, :] * w[:, None]
    return np.einsum("im,km,jm->kij", V, 1 / den, V)


@pytest.mark.parametrize("form, quantity, code", [
    ("receptance", "displacement", 8), ("compliance", "displacement", 8),
    ("dynamic flexibility", "displacement", 8), ("mobility", "velocity", 11),
    ("accelerance", "acceleration", 12), ("inertance", "acceleration", 12)])
def test_form_is_written_and_read_back(tmp_path, frf, form, quantity, code):
    w, H = frf
    p = write_frf_uff(tmp_path / "f.uff", w, H, INS, OUTS, form=form)
    assert pyuff.UFF(str(p)).read_sets()[0]["ordinate_spec_data_type"] == code
    *_, meta = read_frf_uff(p, return_meta=True)
    canonical = {"displacement": "receptance", "velocity": "mobility", "acceleration": "inertance"}[quantity]
    assert meta["form"] == canonical and meta["output_quantity"] == quantity
    assert meta["input_quantities"] == ["force"] * 3


def test_rad_per_s_abscissa_round_trip(tmp_path, frf):
    w, H = frf
    p = write_frf_uff(tmp_path / "r.uff", w, H, INS, OUTS, abscissa_units="rad/s")
    s = pyuff.UFF(str(p)).read_sets()[0]
    assert s["abscissa_axis_units_lab"].strip() == "rad/s"
    assert np.array_equal(s["x"], w)                       # stored in rad/s, not converted
    w2, H2, _, _, meta = read_frf_uff(p, return_meta=True)
    assert np.array_equal(w2, w) and np.array_equal(H2, H)
    assert meta["abscissa_units"] == "rad/s" and meta["abscissa_units_stated"]


def test_file_written_by_pyuff_directly_gives_form_and_units(tmp_path):
    """A receptance file as another tool would write it: pyuff records, rad/s label, ordinate 8."""
    w = np.linspace(2.0, 40.0, 300)
    H = _two_dof_receptance(w)
    sets = []
    for j in range(2):
        for i in range(2):
            sets.append({"type": 58, "binary": 0, "func_type": 4, "rsp_node": i + 1, "rsp_dir": 3,
                         "ref_node": j + 1, "ref_dir": 3, "rsp_ent_name": "NONE", "ref_ent_name": "NONE",
                         "x": w, "data": H[:, i, j], "abscissa_spacing": 0,
                         "abscissa_spec_data_type": 18, "abscissa_axis_units_lab": "rad/s",
                         "ordinate_spec_data_type": 8, "orddenom_spec_data_type": 13})
    p = tmp_path / "peer.uff"
    _write_sets(p, sets)
    w2, H2, ins, outs, meta = read_frf_uff(p, return_meta=True)
    assert ins == ["n1d3", "n2d3"] and outs == ["n1d3", "n2d3"]
    assert meta["form"] == "receptance" and meta["abscissa_units"] == "rad/s"
    # ASCII: pyuff writes the abscissa with 6 and the data with 12 significant digits
    assert np.allclose(w2, w, rtol=1e-5)
    assert np.allclose(H2, H, rtol=1e-9, atol=1e-11 * np.abs(H).max())


def test_blank_abscissa_label_is_read_as_hz(tmp_path):
    f = np.linspace(1, 5, 10)
    rec = _record(f, np.ones(10, complex), "a1", "u1")
    p = tmp_path / "b.uff"
    _write_sets(p, [rec])
    w, _, _, _, meta = read_frf_uff(p, return_meta=True)
    assert np.allclose(w, 2 * np.pi * f)
    assert meta["abscissa_units"] == "Hz" and not meta["abscissa_units_stated"]
    assert meta["form"] == "inertance"                    # ordinate type 12 of _record


def test_mixed_forms_and_bad_units_raise(tmp_path):
    f = np.linspace(1, 5, 10)
    d = np.ones(10, complex)
    r2 = _record(f, d, "a2", "u1")
    r2["ordinate_spec_data_type"] = 8
    p = tmp_path / "x.uff"
    _write_sets(p, [_record(f, d, "a1", "u1"), r2])
    with pytest.raises(ValueError, match="mix ordinate types"):
        read_frf_uff(p)
    r3 = _record(f, d, "a1", "u1")
    r3["abscissa_axis_units_lab"] = "RPM"
    p3 = tmp_path / "u.uff"
    _write_sets(p3, [r3])
    with pytest.raises(ValueError, match="abscissa units 'RPM'; expected Hz or rad/s"):
        read_frf_uff(p3)


def test_output_first_layout_and_its_error_message(tmp_path, frf):
    w, H = frf
    Hy = np.transpose(H, (1, 0, 2))                        # (n_out, n_freq, n_in)
    with pytest.raises(ValueError, match=r"must have shape \(nf, ny, nu\).*pass layout='ny,nf,nu'"):
        write_frf_uff(tmp_path / "l.uff", w, Hy, INS, OUTS)
    # the remedy the message names works
    p = write_frf_uff(tmp_path / "l.uff", w, Hy, INS, OUTS, layout="ny,nf,nu")
    _, H2, _, _ = read_frf_uff(p)
    assert np.array_equal(H2, H)
    _, Hy2, _, _ = read_frf_uff(p, layout="(n_out, n_freq, n_in)")
    assert np.array_equal(Hy2, Hy)
    with pytest.raises(ValueError, match="layout must name the axes"):
        read_frf_uff(p, layout="nf,ny")


def test_form_conflicts_raise(tmp_path, frf):
    w, H = frf
    with pytest.raises(ValueError, match="unknown response form 'impedance'"):
        write_frf_uff(tmp_path / "c.uff", w, H, INS, OUTS, form="impedance")
    with pytest.raises(ValueError, match="means output quantity 'displacement'"):
        write_frf_uff(tmp_path / "c.uff", w, H, INS, OUTS, form="receptance", output_quantity="velocity")
    with pytest.raises(ValueError, match="abscissa_units must be"):
        write_frf_uff(tmp_path / "c.uff", w, H, INS, OUTS, abscissa_units="rpm")
