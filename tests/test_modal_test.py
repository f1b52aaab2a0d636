"""End-to-end tests of the experimenter's entry point: python -m cfs_support identify my.uff."""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import pyuff

from cfs_support.__main__ import main
from cfs_support.modal_test import identify_frf, identify_uff, write_modal_uff
from cfs_support.uff import write_frf_uff

ROOT = Path(__file__).resolve().parent.parent


def _three_dof(w, zeta=(0.02, 0.015, 0.01)):
    """Receptance of a grounded 3-mass chain (m = 1 kg, k = 1000 N/m), modal damping; 3 outputs x 2 inputs."""
    K = 1000.0 * np.array([[2.0, -1.0, 0.0], [-1.0, 2.0, -1.0], [0.0, -1.0, 1.0]])
    lam, V = np.linalg.eigh(K)
    f = np.sqrt(lam)
    z = np.asarray(zeta)
    den = f[None, :] ** 2 - w[:, None] ** 2 + 2j * z[None, :] * f[None, :] * w[:, None]
    H = np.einsum("im,km,jm->kij", V, 1 / den, V[[0, 2], :])
    return f, z, H


@pytest.fixture(scope="module")
def uff_file(tmp_path_factory):
    """The noisy 3-mode receptance test as a UFF-58 file (written once; the tests only read it)."""
    tmp_path = tmp_path_factory.mktemp("uff")
    w = 2 * np.pi * np.linspace(1.0, 12.0, 441)
    f, z, H = _three_dof(w)
    rng = np.random.default_rng(3)
    H = H + 1e-4 * np.abs(H).max() * (rng.standard_normal(H.shape) + 1j * rng.standard_normal(H.shape))
    p = write_frf_uff(tmp_path / "my.uff", w, H, ["F1", "F3"], ["x1", "x2", "x3"], form="receptance",
                      output_nodes=[(1, 3), (2, 3), (3, 3)], input_nodes=[(1, 3), (3, 3)])
    return p, f, z


@pytest.fixture(scope="module")
def dash_m_run(uff_file, tmp_path_factory):
    """``python -m cfs_support identify my.uff --out DIR`` in a subprocess (the entry point's ``main``, run once).

    Issue 12: the identification, its report and its figures were computed twice, once in-process by
    ``main([...])`` and once by this subprocess; both tests now assert on the subprocess's run (its exit
    status is ``main``'s return value).  ``main`` itself still runs in-process in test_cli_modes_and_band
    and test_cli_bad_input_exit_status.  The OpenBLAS kernel under test is passed on.
    """
    path, _, _ = uff_file
    out = tmp_path_factory.mktemp("dash_m") / "m"
    env = {"PYTHONPATH": str(ROOT), "OPENBLAS_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
    if "OPENBLAS_CORETYPE" in os.environ:
        env["OPENBLAS_CORETYPE"] = os.environ["OPENBLAS_CORETYPE"]
    proc = subprocess.run([sys.executable, "-m", "cfs_support", "identify", str(path), "--out", str(out)],
                          capture_output=True, text=True, cwd=ROOT, env=env)
    return proc, out


def test_cli_identify_writes_model_diagram_report_and_overlays(uff_file, dash_m_run):
    _, f, z = uff_file
    proc, out = dash_m_run
    code = proc.returncode                     # main(["identify", path, "--out", out])'s return value
    assert code == 0, proc.stderr
    for name in ("modal_model.uff", "modal_model.json", "stabilisation.png", "stabilisation.svg",
                 "fit_report.txt", "fit_report.json", "frf_overlay.png"):
        assert (out / name).stat().st_size > 0, name
    rep = json.loads((out / "fit_report.json").read_text())
    assert rep["form"] == "receptance" and rep["converged"] and rep["n_modes"] == 3
    assert rep["n_modes_source"] == "stable poles"
    assert all(st["converged"] for st in rep["stages"])
    f_id = np.array([m["frequency_rad_s"] for m in rep["modes"]])
    z_id = np.array([m["damping_ratio"] for m in rep["modes"]])
    # 1e-4 noise on a well-separated 3-mode set: parameter errors of order 1e-5 (f) / 1e-3 (zeta)
    assert np.allclose(f_id, f, rtol=1e-4) and np.allclose(z_id, z, rtol=1e-2)
    # the UFF-55 file holds the same modes, in Hz, and is readable by pyuff
    sets = pyuff.UFF(str(out / "modal_model.uff")).read_sets()
    assert [s["type"] for s in sets] == [55, 55, 55]
    assert np.allclose([s["freq"] for s in sets], f / (2 * np.pi), rtol=1e-4)
    assert np.allclose([s["modal_damp_vis"] for s in sets], z, rtol=1e-2)
    model = json.loads((out / "modal_model.json").read_text())
    assert model["outputs"] == ["x1", "x2", "x3"] and model["inputs"] == ["F1", "F3"]
    assert "stages:" in (out / "fit_report.txt").read_text()


def test_cli_modes_and_band(uff_file, tmp_path):
    path, f, z = uff_file
    out = tmp_path / "band"
    code = main(["identify", str(path), "--modes", "2", "--band", "1", "7.5", "--out", str(out)])
    rep = json.loads((out / "fit_report.json").read_text())
    assert rep["band_hz"] == [1.0, 7.5] and rep["n_modes"] == 2 and rep["n_modes_source"] == "given"
    f_id = np.array([m["frequency_rad_s"] for m in rep["modes"]])
    # the third mode (10.2 Hz) lies above the band: its quasi-static tail biases the two in the band
    assert np.allclose(f_id, f[:2], rtol=2e-3)
    assert code in (0, 2) and (code == 0) == rep["converged"]


def test_cli_bad_input_exit_status(tmp_path, capsys):
    assert main(["identify", str(tmp_path / "none.uff"), "--out", str(tmp_path / "o")]) == 1
    assert "does not exist" in capsys.readouterr().err


def test_python_dash_m_runs(dash_m_run):
    proc, out = dash_m_run
    assert proc.returncode == 0, proc.stderr
    assert "converged" in proc.stdout and (out / "fit_report.json").exists()


def test_identify_frf_layout_and_names():
    w = 2 * np.pi * np.linspace(1.0, 12.0, 441)
    f, z, H = _three_dof(w)
    r = identify_frf(w, np.transpose(H, (1, 0, 2)), 3, form="compliance", layout="(n_out, n_freq, n_in)")
    assert r.form == "receptance" and r.input_names == ["in1", "in2"]
    assert np.allclose(np.sort(r.model.f), f, rtol=1e-9)
    with pytest.raises(ValueError, match="band"):
        identify_frf(w, H, 3, form="receptance", band_hz=(20.0, 30.0))


def test_identify_uff_needs_a_form_when_the_headers_have_none(tmp_path):
    w = 2 * np.pi * np.linspace(1.0, 12.0, 100)
    _, _, H = _three_dof(w)
    p = write_frf_uff(tmp_path / "g.uff", w, H[:, :1, :1], ["F1"], ["x1"], output_quantity="unknown")
    with pytest.raises(ValueError, match="pass form="):
        identify_uff(p)


def test_write_modal_uff_refuses_bad_input(tmp_path):
    with pytest.raises(TypeError, match="ModalModel"):
        write_modal_uff(tmp_path / "m.uff", {"f": [1.0]})
