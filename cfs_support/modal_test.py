"""Your own modal test: identify a modal model from anyone's measured FRFs (thesis Chapter 3, issue 16).

The thesis identifies the CFS from its own FRF data (3.5); this module is the
same identification offered to an experimenter with other data: a UFF-58 file
(or arrays) in, the identified modal model and the evidence for it out.

* :func:`identify_frf` / :func:`identify_uff` -- the automatic path of
  :mod:`cfs_support.identification` with its defaults: stabilisation
  diagram, automatic initial estimates, variable projection and
  Levenberg-Marquardt (:func:`cfs_support.identification.fit_modal`).
  Without ``n_modes`` the number of modes is the number of stable poles in
  the band.  The response form (receptance, mobility, accelerance) is read
  from the file's headers (:func:`cfs_support.uff.read_frf_uff`).
* :func:`write_results` -- writes the identified model (UFF-55 and JSON),
  a stabilisation diagram (PNG and SVG), the fit report (text and JSON, with
  the status of every stage) and FRF overlays (data against model, PNG).
  ``python -m cfs_support identify my.uff`` calls both (:mod:`cfs_support.__main__`).
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .identification import IdentificationResult, fit_modal
from .initial_estimation import initial_estimates, stabilisation
from .modal import ModalModel, canonical_form
from .uff import read_frf_uff
from .validation import as_frd_array, as_frequency_grid

__all__ = ["ModalTestResult", "identify_frf", "identify_uff", "write_modal_uff", "write_results"]


@dataclass
class ModalTestResult:
    """An identified modal model with the data and the evidence for it.

    Attributes
    ----------
    omega : (nf,) array
        Frequencies used (inside the band), rad/s.
    H : (nf, ny, nu) array
        The FRF data used.
    fit : IdentificationResult
        Result of :func:`cfs_support.identification.fit_modal`; ``fit.model``
        is the identified :class:`~cfs_support.modal.ModalModel`.
    form : str
        Response form (``'receptance'``, ``'mobility'``, ``'inertance'``).
    input_names, output_names : list of str
    band_hz : (float, float) or None
        Band requested (Hz).
    n_modes_source : str
        ``'given'`` or ``'stable poles'`` (counted on the stabilisation diagram).
    stabilisation : dict
        :func:`cfs_support.identification.stabilisation` output (orders, pole
        sets, stable flags).
    source : str
        File read, if any.
    """

    omega: np.ndarray
    H: np.ndarray
    fit: IdentificationResult
    form: str
    input_names: list
    output_names: list
    band_hz: tuple | None
    n_modes_source: str
    stabilisation: dict
    source: str = ""
    meta: dict = field(default_factory=dict)

    @property
    def model(self) -> ModalModel:
        """The identified modal model."""
        return self.fit.model

    def report_dict(self) -> dict:
        """The fit report as plain JSON: modes, stage statuses, errors, convergence."""
        m = self.model
        stages = [{k: (v if isinstance(v, (str, int, float, bool)) or v is None else str(v))
                   for k, v in st.items()} for st in self.fit.info.get("stages", [])]
        return {
            "source": self.source, "form": self.form, "band_hz": self.band_hz,
            "n_frequencies": int(self.omega.size), "inputs": self.input_names, "outputs": self.output_names,
            "n_modes": int(m.n_modes), "n_modes_source": self.n_modes_source,
            "modes": [{"mode": k + 1, "frequency_hz": float(m.f[k] / (2 * np.pi)), "frequency_rad_s": float(m.f[k]),
                       "damping_ratio": float(m.zeta[k])} for k in range(m.n_modes)],
            "converged": bool(self.fit.converged), "message": self.fit.message, "method": self.fit.method,
            "iterations": int(self.fit.n_iter), "initial_error": self.fit.initial_error,
            "final_error": self.fit.final_error, "noise_floor": self.fit.info.get("noise_floor"),
            "stages": stages, "wall_time_s": float(self.fit.wall_time),
        }

    def report_text(self) -> str:
        """The fit report as text (what :meth:`report_dict` holds)."""
        d = self.report_dict()
        lines = [f"Modal identification of {d['source'] or 'FRF data'}",
                 f"form {d['form']}, {d['n_frequencies']} frequencies"
                 + (f" in {d['band_hz'][0]:g}-{d['band_hz'][1]:g} Hz" if d["band_hz"] else ""),
                 f"{len(d['outputs'])} outputs x {len(d['inputs'])} inputs; "
                 f"{d['n_modes']} modes ({d['n_modes_source']})",
                 "", self.fit.report(), "", "stages:"]
        for st in d["stages"]:
            lines.append("  " + "; ".join(f"{k}={v}" for k, v in st.items()))
        lines += ["", f"{'mode':>4} {'f (Hz)':>12} {'f (rad/s)':>12} {'zeta':>10}"]
        for md in d["modes"]:
            lines.append(f"{md['mode']:>4} {md['frequency_hz']:>12.6g} {md['frequency_rad_s']:>12.6g} "
                         f"{md['damping_ratio']:>10.4g}")
        return "\n".join(lines) + "\n"


def _band(omega, H, band_hz):
    if band_hz is None:
        return omega, H, None
    try:
        lo, hi = (float(v) for v in band_hz)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"band must be a pair (low, high) in Hz, got {band_hz!r}") from exc
    if not (0 <= lo < hi):
        raise ValueError(f"band must satisfy 0 <= low < high (Hz), got ({lo}, {hi})")
    f = omega / (2 * np.pi)
    sel = (f >= lo) & (f <= hi)
    if sel.sum() < 3:
        raise ValueError(f"the band {lo:g}-{hi:g} Hz holds {int(sel.sum())} of the data's frequencies "
                         f"({f[0]:.4g}-{f[-1]:.4g} Hz); at least 3 are needed")
    return omega[sel], H[sel], (lo, hi)


def identify_frf(omega: np.ndarray, H: np.ndarray, n_modes: int | None = None, *, form: str = "inertance",
                 band_hz: tuple | None = None, layout: str | None = None, input_names: list | None = None,
                 output_names: list | None = None, progress: bool = False, source: str = "",
                 **fit_options) -> ModalTestResult:
    """Identify a modal model from MIMO FRF data with the package's defaults.

    Parameters
    ----------
    omega : (nf,) array
        Frequencies, rad/s.
    H : array
        FRF data, ``(nf, ny, nu)`` unless ``layout`` says otherwise (e.g.
        ``'ny,nf,nu'``, :func:`cfs_support.validation.frd_layout`).
    n_modes : int, optional
        Number of modes; default: the number of stable poles in the band
        (:func:`cfs_support.identification.stabilisation`).
    form : str
        Response form of the data: ``'receptance'`` (aliases ``'compliance'``,
        ``'dynamic flexibility'``), ``'mobility'``, ``'inertance'`` (alias
        ``'accelerance'``).
    band_hz : (float, float), optional
        Fit only the data inside this band (Hz).
    input_names, output_names : list of str, optional
    progress : bool
        tqdm progress bar of the fit.
    **fit_options
        Passed to :func:`cfs_support.identification.fit_modal`.

    Returns
    -------
    ModalTestResult
    """
    w = as_frequency_grid(omega)
    A = as_frd_array(H, nf=w.size, layout=layout)
    form = canonical_form(form)
    w, A, band = _band(w, A, band_hz)
    ny, nu = A.shape[1:]
    input_names = [f"in{j + 1}" for j in range(nu)] if input_names is None else list(input_names)
    output_names = [f"out{i + 1}" for i in range(ny)] if output_names is None else list(output_names)
    if len(input_names) != nu or len(output_names) != ny:
        raise ValueError(f"{len(output_names)} output and {len(input_names)} input names for data with "
                         f"{ny} outputs x {nu} inputs")
    stab = stabilisation(w, A)
    if n_modes is None:
        n_modes = int(stab["n_stable"])
        if n_modes < 1:
            raise ValueError("no stable poles were found in the band: give n_modes or widen the band")
        how = "stable poles"
    else:
        how = "given"
    initial = initial_estimates(w, A, n_modes, form=form, residual=fit_options.get("residual", "full") != "none",
                                hold_fs=fit_options.get("hold_fs"))
    fit = fit_modal(w, A, initial=initial, progress=progress, **fit_options)
    return ModalTestResult(omega=w, H=A, fit=fit, form=form, input_names=input_names, output_names=output_names,
                           band_hz=band, n_modes_source=how, stabilisation=stab, source=source)


def identify_uff(path: str | Path, n_modes: int | None = None, *, band_hz: tuple | None = None,
                 form: str | None = None, progress: bool = False, **fit_options) -> ModalTestResult:
    """:func:`identify_frf` on a UFF-58 file; the form comes from its headers unless ``form`` is given.

    Raises
    ------
    ValueError
        The file cannot be read as an FRF set (:func:`cfs_support.uff.read_frf_uff`),
        or its headers state no response form and ``form`` is not given.
    """
    omega, H, ins, outs, meta = read_frf_uff(path, return_meta=True)
    if form is None:
        form = meta["form"]
        if form is None:
            raise ValueError(f"{path}: the ordinate type of the records is {meta['output_quantity']!r}, not a "
                             f"displacement, velocity or acceleration; pass form= (e.g. --form receptance)")
    res = identify_frf(omega, H, n_modes, form=form, band_hz=band_hz, input_names=ins, output_names=outs,
                       progress=progress, source=str(path), **fit_options)
    res.meta = meta
    return res


def write_modal_uff(path: str | Path, model: ModalModel, output_names: list | None = None,
                    description: str = "cfs_support identified modal model") -> Path:
    """Write the modes of ``model`` as UFF-55 records (normal modes, one record per mode).

    Each record holds the frequency (Hz), the viscous damping ratio and the
    output weights ``c^(m)`` as the mode shape, one node per output (node
    ``i + 1``, direction 1: ``r1``); ``id2`` lists the output names.  The
    modal-weight gauge (5.3.1) is that of the model (the input weights ``b``
    are in the JSON file of :func:`write_results`).
    """
    import pyuff

    if not isinstance(model, ModalModel):
        raise TypeError(f"model must be a ModalModel, got {type(model).__name__}")
    path = Path(path)
    if path.exists():
        path.unlink()
    names = [f"out{i + 1}" for i in range(model.ny)] if output_names is None else list(output_names)
    if len(names) != model.ny:
        raise ValueError(f"{len(names)} output names for a model with {model.ny} outputs")
    sets = []
    nodes = np.arange(1, model.ny + 1)
    zero = np.zeros(model.ny)
    for m in range(model.n_modes):
        sets.append({"type": 55, "id1": description[:80], "id2": ("outputs: " + " ".join(names))[:80],
                     "id3": f"form {model.form}", "id4": "NONE", "id5": "NONE",
                     "model_type": 1, "analysis_type": 2, "data_ch": 2, "spec_data_type": 8, "data_type": 2,
                     "n_data_per_node": 3, "r1": model.c[:, m].astype(float), "r2": zero, "r3": zero,
                     "node_nums": nodes, "load_case": 1, "mode_n": m + 1, "modal_m": 0.0,
                     "freq": float(model.f[m] / (2 * np.pi)), "modal_damp_vis": float(model.zeta[m]),
                     "modal_damp_his": 0.0})
    pyuff.UFF(str(path)).write_sets(sets, mode="add")
    return path


def _plot_stabilisation(res, path_png, path_svg):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    st = res.stabilisation
    fig, ax = plt.subplots(figsize=(8, 5))
    for order, (f, _), stable in zip(st["orders"], st["pole_sets"], st["stable_flags"]):
        fh = np.asarray(f) / (2 * np.pi)
        s = np.asarray(stable, bool)
        ax.plot(fh[~s], np.full((~s).sum(), order), "o", mfc="none", mec="0.6", ms=4)
        ax.plot(fh[s], np.full(s.sum(), order), "+", color="tab:red", ms=6)
    for fm in res.model.f / (2 * np.pi):
        ax.axvline(fm, color="tab:green", lw=0.8, alpha=0.6)
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel(f"model order ({st['method']})")
    ax2 = ax.twinx()
    rms = np.sqrt(np.mean(np.abs(res.H) ** 2, axis=(1, 2)))
    ax2.semilogy(res.omega / (2 * np.pi), rms, color="k", lw=0.8)
    ax2.set_ylabel("RMS of the FRFs")
    ax.set_title("stabilisation diagram: + stable pole, o other pole, | identified mode")
    fig.tight_layout()
    fig.savefig(path_png, dpi=120)
    fig.savefig(path_svg)
    plt.close(fig)


def _plot_overlays(res, path_png):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ny, nu = res.H.shape[1:]
    Hm = res.model.frd(res.omega)
    fh = res.omega / (2 * np.pi)
    fig, axes = plt.subplots(ny, nu, figsize=(3.2 * nu + 1, 1.9 * ny + 1), sharex=True, squeeze=False)
    for i in range(ny):
        for j in range(nu):
            ax = axes[i, j]
            ax.semilogy(fh, np.abs(res.H[:, i, j]), color="0.5", lw=0.8, label="data")
            ax.semilogy(fh, np.abs(Hm[:, i, j]), color="tab:red", lw=0.8, label="model")
            ax.set_title(f"{res.output_names[i]}/{res.input_names[j]}", fontsize="small")
            ax.tick_params(labelsize="x-small")
    axes[0, 0].legend(fontsize="x-small")
    for ax in axes[-1]:
        ax.set_xlabel("frequency (Hz)", fontsize="small")
    fig.tight_layout()
    fig.savefig(path_png, dpi=100)
    plt.close(fig)


def write_results(res: ModalTestResult, out_dir: str | Path) -> dict:
    """Write the identified model, the stabilisation diagram, the fit report and FRF overlays.

    Files in ``out_dir`` (created): ``modal_model.uff`` (UFF-55),
    ``modal_model.json`` (:meth:`ModalModel.to_dict` with the channel names),
    ``stabilisation.png`` / ``.svg``, ``fit_report.txt`` / ``.json``,
    ``frf_overlay.png``.

    Returns
    -------
    dict
        ``{kind: Path}`` of the files written.
    """
    if not isinstance(res, ModalTestResult):
        raise TypeError(f"res must be a ModalTestResult, got {type(res).__name__}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"model_uff": out / "modal_model.uff", "model_json": out / "modal_model.json",
             "stabilisation_png": out / "stabilisation.png", "stabilisation_svg": out / "stabilisation.svg",
             "report_txt": out / "fit_report.txt", "report_json": out / "fit_report.json",
             "overlay_png": out / "frf_overlay.png"}
    write_modal_uff(paths["model_uff"], res.model, res.output_names)
    model = {"model": res.model.to_dict(), "inputs": res.input_names, "outputs": res.output_names,
             "units": {"f": "rad/s", "zeta": "fraction of critical"}, "converged": bool(res.fit.converged)}
    paths["model_json"].write_text(json.dumps(model, indent=1) + "\n")
    paths["report_json"].write_text(json.dumps(res.report_dict(), indent=1, default=str) + "\n")
    paths["report_txt"].write_text(res.report_text())
    _plot_stabilisation(res, paths["stabilisation_png"], paths["stabilisation_svg"])
    _plot_overlays(res, paths["overlay_png"])
    return paths
