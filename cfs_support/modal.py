"""The modal model of the Caltech Flexible Structure (thesis eqs. 3.1, 5.1, 5.2).

The frequency response from input ``j`` to output ``i`` is modelled as a sum
of ``M`` classically damped modes plus a quasi-static residual (eq. 3.1):

.. math::

    T_{ij}(\\omega) = \\Big[\\sum_{m=1}^{M}
        \\frac{c_i^{(m)} b_j^{(m)}\\, n(\\omega)}
             {(f_m^2-\\omega^2) + 2\\sqrt{-1} f_m \\zeta_m \\omega}
        + R_{ij}\\Big]\\; A_j(\\omega)

with the numerator ``n(w) = -w**2`` (``'inertance'``: force in, acceleration
out), ``j*w`` (``'mobility'``, velocity out) or ``1`` (``'receptance'``,
displacement out); for the last two the residual is removed (5.3).  ``R`` is
the quasi-static residual ``b^r c^r`` of eq. 3.1 (stored as a full
``ny x nu`` matrix, which includes the thesis's rank-one product).  ``A_j`` is
the actuator-dynamics factor of a displacement-commanded input (3.4.2,
eq. 5.2), applied only to the columns of those inputs:

.. math::

    A_j(\\omega) = \\frac{m_j(-\\omega^2)}{(\\sqrt{-1}\\omega+p_1)(\\sqrt{-1}\\omega+p_2)},

and ``A_j = 1`` for every other input.

The model is unique up to one *modal weight* per mode (5.3.1):
``c^(m) -> alpha^(m) c^(m)``, ``b^(m) -> b^(m) / alpha^(m)`` leaves every
``T_ij`` unchanged (:meth:`ModalModel.scale_modal_weights`).
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import control
import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike

from .validation import as_finite_matrix, as_frequency_grid

__all__ = [
    "ModalModel",
    "FORMS",
    "FORM_ALIASES",
    "FormMismatchWarning",
    "canonical_form",
    "modal_factor",
    "modal_factor_on_grid",
    "modal_sum",
    "actuator_factor",
    "synthesised_attachment_model",
    "real_mode_model",
    "classical_damping_matrix",
    "with_actuator_input",
    "residue_norms",
    "undamped_frequencies",
    "complex_mode_shapes",
]

FORMS = ("inertance", "mobility", "receptance")
#: usual names of the response forms (5.3): accelerance = inertance (acceleration / force); compliance =
#: dynamic flexibility = receptance (displacement / force); mobility (velocity / force)
FORM_ALIASES = {"inertance": "inertance", "accelerance": "inertance", "mobility": "mobility",
                "receptance": "receptance", "compliance": "receptance", "dynamic flexibility": "receptance"}


class FormMismatchWarning(UserWarning):
    """The stated response form disagrees with the data's frequency dependence (their slope off resonance).

    Raised by :func:`cfs_support.initial_estimation.check_form`.
    """


def canonical_form(form: str) -> str:
    """The package's name of a response form (5.3): ``'inertance'``, ``'mobility'`` or ``'receptance'``.

    Accepts the usual aliases, case-insensitive, with ``-`` or ``_`` for blanks:
    ``'accelerance'`` for inertance (acceleration / force), ``'compliance'`` and
    ``'dynamic flexibility'`` for receptance (displacement / force).

    Raises
    ------
    TypeError
        If ``form`` is not a string.
    ValueError
        For any other name; the message lists the accepted ones.
    """
    if not isinstance(form, str):
        raise TypeError(f"form must be a string, got {type(form).__name__}")
    key = " ".join(form.strip().lower().replace("-", " ").replace("_", " ").split())
    if key not in FORM_ALIASES:
        aliases = ", ".join(repr(a) for a in sorted(set(FORM_ALIASES) - set(FORMS)))
        raise ValueError(f"form must be one of {FORMS} or an alias ({aliases}), got {form!r}")
    return FORM_ALIASES[key]


def _numerator(omega, form):
    """Numerator ``n(w)`` of the modal fraction for a response ``form``."""
    if form == "inertance":
        return -(omega**2) + 0j
    if form == "mobility":
        return 1j * omega
    if form == "receptance":
        return np.ones_like(omega) + 0j
    raise ValueError(f"form must be one of {FORMS}, got {form!r}")


def modal_factor(omega: ArrayLike, f: ArrayLike, zeta: ArrayLike, form: str = "inertance") -> np.ndarray:
    """Modal fractions ``Q(m, k)`` of Fig. 5.1 on a frequency grid.

    ``Q[k, m] = n(w_k) / ((f_m**2 - w_k**2) + 2j f_m zeta_m w_k)``.

    Parameters
    ----------
    omega : (nf,) array
        Frequencies in rad/s.
    f, zeta : (M,) arrays
        Natural frequencies (rad/s) and damping ratios.
    form : {'inertance', 'mobility', 'receptance'}

    Returns
    -------
    Q : (nf, M) complex array

    See Also
    --------
    modal_factor_on_grid : the same with the grid's terms computed once, for many evaluations.
    """
    return modal_factor_on_grid(omega, form)(f, zeta)


def modal_factor_on_grid(omega: ArrayLike, form: str = "inertance") -> Callable[[ArrayLike, ArrayLike], np.ndarray]:
    """:func:`modal_factor` on a fixed frequency grid, as a function of the poles.

    The terms of the grid alone (``w_k**2`` and the numerator ``n(w_k)``) are
    computed once; each call then costs only the pole-dependent arithmetic
    (the fits of 3.2 evaluate the model many thousand times on one grid).
    A call gives exactly what :func:`modal_factor` gives (the same operations
    in the same order; :func:`modal_factor` is this function).

    Parameters
    ----------
    omega : (nf,) array
        Frequencies in rad/s.
    form : {'inertance', 'mobility', 'receptance'}

    Returns
    -------
    callable
        ``q(f, zeta) -> Q``, the ``(nf, M)`` complex modal fractions of
        natural frequencies ``f`` (rad/s) and damping ratios ``zeta``.
    """
    w = np.asarray(omega, float)[:, None]
    w2 = w**2
    num = -w2 + 0j if form == "inertance" else _numerator(w, form)

    def q(f: ArrayLike, zeta: ArrayLike) -> np.ndarray:
        f = np.asarray(f, float)[None, :]
        z = np.asarray(zeta, float)[None, :]
        return num / ((f**2 - w2) + 2j * f * z * w)

    return q


def modal_sum(Q: np.ndarray, c: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The modal sum of eq. 3.1, ``S[k, i, j] = sum_m Q[k, m] c[i, m] b[m, j]``.

    The same arithmetic as ``np.einsum("km,im,mj->kij", Q, c, b, optimize=True)``
    (the greedy order: the real residues ``c_i^(m) b_j^(m)`` first, then one
    matrix product with ``Q``), without einsum's per-call path parsing, which
    dominates the cost on the small problems of Tables 3.1-3.2 (the thesis
    algorithm evaluates the model some 10^5 times there).

    Parameters
    ----------
    Q : (nf, M) complex array
        Modal fractions (:func:`modal_factor`).
    c : (ny, M) array
        Output weights ``c_i^(m)``.
    b : (M, nu) array
        Input weights ``b_j^(m)``.

    Returns
    -------
    S : (nf, ny, nu) complex array
        (A transposed view of the ``(ny, nu, nf)`` product.)
    """
    ny, M = c.shape
    nu = b.shape[1]
    residues = b.T.reshape(1, nu, M) * c.reshape(ny, 1, M)  # (ny, nu, M): c_i^(m) b_j^(m)
    return np.matmul(residues.reshape(ny * nu, M), Q.T).reshape(ny, nu, Q.shape[0]).transpose(2, 0, 1)


def actuator_factor(omega: ArrayLike, gain: float, poles: ArrayLike) -> np.ndarray:
    """Actuator-dynamics factor of eq. 5.2 for one displacement-commanded input.

    ``gain * (-w**2) / ((j w + p1) (j w + p2))``.

    Parameters
    ----------
    omega : (nf,) array
    gain : float
        Actuator gain ``m_j``.
    poles : (2,) array_like
        ``(p1, p2)``; real, or a complex-conjugate pair.  Stable poles
        (left half plane ``s = -p``) need ``Re p > 0``.
    """
    w = np.asarray(omega, float)
    p1, p2 = poles
    return gain * (-(w**2)) / ((1j * w + p1) * (1j * w + p2))


@dataclass
class ModalModel:
    """Modal model of eq. 3.1 / 5.1 with optional actuator dynamics (eq. 5.2).

    Parameters
    ----------
    f : (M,) array
        Natural frequencies ``f_m`` in rad/s.
    zeta : (M,) array
        Damping ratios ``zeta_m`` (per unit of critical).
    c : (ny, M) array
        Output weights ``c_i^(m)``.
    b : (M, nu) array
        Input weights ``b_j^(m)``.
    residual : (ny, nu) array, optional
        Quasi-static residual ``b_j^r c_i^r`` of eq. 3.1 (any ``ny x nu``
        matrix).  Must be zero unless ``form='inertance'``.
    form : {'inertance', 'mobility', 'receptance'}
        Numerator ``-w**2``, ``j w`` or ``1`` (5.3).
    actuator_inputs : sequence of int, optional
        Indices of displacement-commanded inputs that carry the actuator
        factor of eq. 5.2 (3.4.2).
    actuator_gain : (na,) array, optional
        Gains ``m_j`` of those inputs (default 1).
    actuator_poles : (na, 2) array, optional
        Poles ``(p1, p2)`` of each of those inputs; real or a conjugate pair.

    Notes
    -----
    Evaluate with :meth:`frd` (or call the model); convert with
    :meth:`to_statespace`.
    """

    f: np.ndarray
    zeta: np.ndarray
    c: np.ndarray
    b: np.ndarray
    residual: np.ndarray | None = None
    form: str = "inertance"
    actuator_inputs: tuple = ()
    actuator_gain: np.ndarray | None = None
    actuator_poles: np.ndarray | None = None
    info: dict = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self) -> None:
        f = np.atleast_1d(np.asarray(self.f, dtype=float))
        zeta = np.atleast_1d(np.asarray(self.zeta, dtype=float))
        if f.ndim != 1 or zeta.shape != f.shape:
            raise ValueError(
                f"f and zeta must be 1-D arrays of the same length (one per mode), "
                f"got shapes {f.shape} and {zeta.shape}"
            )
        if not (np.all(np.isfinite(f)) and np.all(np.isfinite(zeta))):
            raise ValueError("f and zeta contain NaN or inf")
        if np.any(f <= 0):
            raise ValueError("natural frequencies f must be positive (rad/s)")
        if np.any(zeta < 0):
            raise ValueError("damping ratios zeta must be non-negative")
        M = f.size
        c = as_finite_matrix(np.asarray(self.c, dtype=float).reshape(-1, M) if np.ndim(self.c) < 2 else self.c,
                             name="c", shape=(None, M)).astype(float)
        b = as_finite_matrix(np.asarray(self.b, dtype=float).reshape(M, -1) if np.ndim(self.b) < 2 else self.b,
                             name="b", shape=(M, None)).astype(float)
        ny, nu = c.shape[0], b.shape[1]
        self.form = canonical_form(self.form)
        if self.residual is None:
            R = np.zeros((ny, nu))
        else:
            R = as_finite_matrix(self.residual, name="residual", shape=(ny, nu)).astype(float)
        if self.form != "inertance" and np.any(R != 0):
            raise ValueError(
                f"a quasi-static residual is only part of the inertance model (5.3); "
                f"form={self.form!r} needs residual = 0"
            )
        act = tuple(int(j) for j in np.atleast_1d(np.asarray(self.actuator_inputs, dtype=int)))
        if len(set(act)) != len(act) or any(j < 0 or j >= nu for j in act):
            raise ValueError(f"actuator_inputs {act} must be distinct input indices in 0..{nu - 1}")
        na = len(act)
        if na:
            g = np.ones(na) if self.actuator_gain is None else np.atleast_1d(np.asarray(self.actuator_gain, float))
            if g.shape != (na,) or not np.all(np.isfinite(g)):
                raise ValueError(f"actuator_gain must hold {na} finite gains, got {g!r}")
            if self.actuator_poles is None:
                raise ValueError("actuator_poles (p1, p2) are needed for each actuator input")
            p = np.asarray(self.actuator_poles, dtype=complex).reshape(-1, 2) if np.size(self.actuator_poles) else None
            if p is None or p.shape != (na, 2) or not np.all(np.isfinite(p)):
                raise ValueError(f"actuator_poles must have shape ({na}, 2), got {np.shape(self.actuator_poles)}")
            for k in range(na):
                s = p[k, 0] + p[k, 1]
                pr = p[k, 0] * p[k, 1]
                if abs(s.imag) > 1e-9 * max(1.0, abs(s)) or abs(pr.imag) > 1e-9 * max(1.0, abs(pr)):
                    raise ValueError("actuator_poles must be real or a complex-conjugate pair")
            if np.all(p.imag == 0):
                p = p.real
        else:
            g, p = None, None
        self.f, self.zeta, self.c, self.b, self.residual = f, zeta, c, b, R
        self.actuator_inputs, self.actuator_gain, self.actuator_poles = act, g, p

    # ------------------------------------------------------------------ sizes
    @property
    def n_modes(self) -> int:
        """Number of modes ``M``."""
        return self.f.size

    @property
    def ny(self) -> int:
        """Number of outputs."""
        return self.c.shape[0]

    @property
    def nu(self) -> int:
        """Number of inputs."""
        return self.b.shape[1]

    @property
    def n_states(self) -> int:
        """Number of states of :meth:`to_statespace` (2 per mode, 2 per actuator)."""
        return 2 * self.n_modes + 2 * len(self.actuator_inputs)

    # ------------------------------------------------------------- evaluation
    def actuator_factors(self, omega: ArrayLike) -> np.ndarray:
        """Per-input factors ``A_j(w)`` (eq. 5.2) as an ``(nf, nu)`` array (1 where none)."""
        w = as_frequency_grid(omega)
        A = np.ones((w.size, self.nu), dtype=complex)
        for k, j in enumerate(self.actuator_inputs):
            A[:, j] = actuator_factor(w, self.actuator_gain[k], self.actuator_poles[k])
        return A

    def frd(self, omega: ArrayLike, modes: Sequence[int] | None = None) -> np.ndarray:
        """Frequency response on a grid, eq. 3.1 (times eq. 5.2 where applicable).

        Parameters
        ----------
        omega : (nf,) array
            Strictly increasing frequencies in rad/s.
        modes : sequence of int, optional
            Evaluate only these modes (the residual is then omitted).

        Returns
        -------
        H : (nf, ny, nu) complex array
        """
        w = as_frequency_grid(omega)
        idx = np.arange(self.n_modes) if modes is None else np.asarray(modes, int)
        Q = modal_factor(w, self.f[idx], self.zeta[idx], self.form)
        H = modal_sum(Q, self.c[:, idx], self.b[idx, :])
        if modes is None:
            H = H + self.residual[None, :, :]
        if self.actuator_inputs:
            H = H * self.actuator_factors(w)[:, None, :]
        return H

    __call__ = frd

    def mode_contributions(self, omega: ArrayLike) -> np.ndarray:
        """Each mode's response alone: ``(M, nf, ny, nu)`` (without residual)."""
        return np.stack([self.frd(omega, modes=[m]) for m in range(self.n_modes)])

    # --------------------------------------------------------- modal weights
    def scale_modal_weights(self, alpha: ArrayLike) -> ModalModel:
        """Rescale by modal weights ``alpha`` (5.3.1): ``c*alpha``, ``b/alpha``.

        The frequency response is unchanged; only the split of each mode's
        residue ``c^(m) b^(m)`` between outputs and inputs changes.

        Parameters
        ----------
        alpha : (M,) array_like
            Non-zero modal weights, one per mode.

        Returns
        -------
        ModalModel
        """
        a = np.atleast_1d(np.asarray(alpha, dtype=float))
        if a.shape != (self.n_modes,):
            raise ValueError(f"alpha must hold one modal weight per mode ({self.n_modes}), got shape {a.shape}")
        if not np.all(np.isfinite(a)) or np.any(a == 0):
            raise ValueError("modal weights alpha must be finite and non-zero")
        return replace(self, c=self.c * a[None, :], b=self.b / a[:, None], info=dict(self.info))

    def normalized(self, input: int | None = None, output: int | None = None) -> tuple[ModalModel, np.ndarray]:
        """Fix the modal-weight gauge so ``b[m, input] = 1`` (or ``c[output, m] = 1``).

        This is the normalisation used in Table 3.2 (actuator 1 weights
        equal to 1).  Returns ``(model, alpha)`` with
        ``model = self.scale_modal_weights(alpha)``.
        """
        if (input is None) == (output is None):
            raise ValueError("give exactly one of input= or output=")
        if input is not None:
            ref = self.b[:, int(input)]
            alpha = ref.copy()
        else:
            ref = self.c[int(output), :]
            alpha = 1.0 / ref
        if np.any(ref == 0):
            raise ValueError("cannot normalise: a reference weight is zero for some mode")
        return self.scale_modal_weights(alpha), alpha

    def balanced(self) -> ModalModel:
        """Gauge with ``||c^(m)|| = ||b^(m)||`` for every mode (well conditioned)."""
        nc = np.linalg.norm(self.c, axis=0)
        nb = np.linalg.norm(self.b, axis=1)
        alpha = np.where((nc > 0) & (nb > 0), np.sqrt(np.where(nc > 0, nb / np.where(nc > 0, nc, 1), 1)), 1.0)
        return self.scale_modal_weights(alpha)

    def sorted(self) -> ModalModel:
        """Copy with the modes sorted by increasing frequency."""
        o = np.argsort(self.f, kind="stable")
        return replace(self, f=self.f[o], zeta=self.zeta[o], c=self.c[:, o], b=self.b[o, :], info=dict(self.info))

    def select(self, modes: Sequence[int] | None = None, outputs: Sequence[int] | None = None,
               inputs: Sequence[int] | None = None) -> ModalModel:
        """Sub-model with a subset of modes / outputs / inputs.

        Selecting modes keeps the residual; selecting inputs keeps the
        actuator dynamics of the selected inputs.
        """
        m = np.arange(self.n_modes) if modes is None else np.atleast_1d(np.asarray(modes, int))
        o = np.arange(self.ny) if outputs is None else np.atleast_1d(np.asarray(outputs, int))
        i = np.arange(self.nu) if inputs is None else np.atleast_1d(np.asarray(inputs, int))
        act, g, p = [], [], []
        for k, j in enumerate(self.actuator_inputs):
            if j in i:
                act.append(int(np.flatnonzero(i == j)[0]))
                g.append(self.actuator_gain[k])
                p.append(self.actuator_poles[k])
        return ModalModel(
            f=self.f[m], zeta=self.zeta[m], c=self.c[np.ix_(o, m)], b=self.b[np.ix_(m, i)],
            residual=self.residual[np.ix_(o, i)], form=self.form, actuator_inputs=tuple(act),
            actuator_gain=np.array(g) if act else None, actuator_poles=np.array(p) if act else None,
        )

    def copy(self) -> ModalModel:
        """Deep copy."""
        return replace(
            self, f=self.f.copy(), zeta=self.zeta.copy(), c=self.c.copy(), b=self.b.copy(),
            residual=self.residual.copy(), info=dict(self.info),
            actuator_gain=None if self.actuator_gain is None else self.actuator_gain.copy(),
            actuator_poles=None if self.actuator_poles is None else self.actuator_poles.copy(),
        )

    # ---------------------------------------------------------- serialising
    def to_dict(self) -> dict:
        """Plain-JSON dictionary (lists of floats); inverse of :meth:`from_dict`."""
        d = {
            "f": self.f.tolist(), "zeta": self.zeta.tolist(), "c": self.c.tolist(), "b": self.b.tolist(),
            "residual": self.residual.tolist(), "form": self.form,
            "actuator_inputs": list(self.actuator_inputs),
        }
        if self.actuator_inputs:
            p = np.asarray(self.actuator_poles, complex)
            d["actuator_gain"] = self.actuator_gain.tolist()
            d["actuator_poles"] = [[[z.real, z.imag] for z in row] for row in p]
        return d

    @classmethod
    def from_dict(cls, d: dict) -> ModalModel:
        """Model from :meth:`to_dict` output."""
        kw = {k: d[k] for k in ("f", "zeta", "c", "b", "residual", "form") if k in d}
        if d.get("actuator_inputs"):
            kw["actuator_inputs"] = tuple(d["actuator_inputs"])
            kw["actuator_gain"] = d["actuator_gain"]
            kw["actuator_poles"] = [[complex(re, im) for re, im in row] for row in d["actuator_poles"]]
        return cls(**kw)

    # ------------------------------------------------------------ state space
    def to_statespace(self) -> control.StateSpace:
        """Exact real state-space realisation (python-control ``StateSpace``).

        Each mode is one 2x2 block of a block-diagonal ``A`` in the scaled
        states ``x = (f_m q_m, dq_m/dt)`` (``q_m`` the modal displacement):
        ``A_m = [[0, f_m], [-f_m, -2 zeta_m f_m]]``, ``B_m = [0; b^(m)]``.  The
        output rows are ``c^(m) [-f_m, -2 zeta_m f_m]`` with feedthrough
        ``c^(m) b^(m)`` (inertance), ``c^(m) [0, 1]`` (mobility) or
        ``c^(m) [1/f_m, 0]`` (receptance); the residual adds to ``D``.
        Each actuator of eq. 5.2 adds two states in series in front of its
        input (companion form of ``m s^2 / (s^2 + (p1+p2) s + p1 p2)``).
        The realisation is written out directly (rather than with
        ``control.series``) so the block structure is kept and exact.

        Returns
        -------
        control.StateSpace
            States ordered: 2 per mode (mode order), then 2 per actuator.
        """

        M, ny, nu = self.n_modes, self.ny, self.nu
        n = 2 * M
        As = np.zeros((n, n))
        Bs = np.zeros((n, nu))
        Cs = np.zeros((ny, n))
        Ds = self.residual.copy()
        for m in range(M):
            f, z = self.f[m], self.zeta[m]
            s = slice(2 * m, 2 * m + 2)
            As[s, s] = [[0.0, f], [-f, -2.0 * z * f]]
            Bs[2 * m + 1, :] = self.b[m, :]
            cm = self.c[:, m]
            if self.form == "inertance":
                Cs[:, 2 * m] = -f * cm
                Cs[:, 2 * m + 1] = -2.0 * z * f * cm
                Ds += np.outer(cm, self.b[m, :])
            elif self.form == "mobility":
                Cs[:, 2 * m + 1] = cm
            else:
                Cs[:, 2 * m] = cm / f
        na = len(self.actuator_inputs)
        if na == 0:
            return control.ss(As, Bs, Cs, Ds)
        # Actuator pre-filter: nu -> nu, identity on plain inputs.
        Aa = np.zeros((2 * na, 2 * na))
        Ba = np.zeros((2 * na, nu))
        Ca = np.zeros((nu, 2 * na))
        Da = np.eye(nu)
        for k, j in enumerate(self.actuator_inputs):
            p1, p2 = self.actuator_poles[k]
            a1 = float(np.real(p1 + p2))
            a0 = float(np.real(p1 * p2))
            g = float(self.actuator_gain[k])
            s = slice(2 * k, 2 * k + 2)
            Aa[s, s] = [[0.0, 1.0], [-a0, -a1]]
            Ba[2 * k + 1, j] = 1.0
            Ca[j, s] = [-g * a0, -g * a1]
            Da[j, j] = g
        A = np.block([[As, Bs @ Ca], [np.zeros((2 * na, n)), Aa]])
        B = np.vstack([Bs @ Da, Ba])
        C = np.hstack([Cs, Ds @ Ca])
        D = Ds @ Da
        return control.ss(A, B, C, D)

    def poles(self) -> np.ndarray:
        """Continuous-time structural poles, roots of ``s^2 + 2 zeta f s + f^2`` (2M,)."""
        disc = np.sqrt((self.zeta**2 - 1).astype(complex))
        p = self.f * (-self.zeta + disc)
        q = self.f * (-self.zeta - disc)
        return np.concatenate([p, q])


def synthesised_attachment_model(base: ModalModel, alpha: ArrayLike, *, drive_input: int = 0, attach_output: int = 1,
                                 drive_residual: ArrayLike | None = None) -> ModalModel:
    """Attachment model with synthesised input weights at the connection point (5.6, Table 5.4).

    A structure identified with a force only at its drive point gets a
    second input at the attachment point whose input weights are
    synthesised from the mass test, ``b_attach = alpha * c_attach`` (5.4):
    ``alpha`` are the modal weights identified from the mass-modified
    frequencies and ``c_attach`` the identified output weights of the
    sensor at the attachment point.  The outputs are those of ``base``;
    the inputs are ``[drive force, attachment force]``.  No residual is
    synthesised for the attachment column (no residual modal weight
    ``alpha^(r)`` is identified, 5.7).

    Parameters
    ----------
    base : ModalModel
        Identified model (inertance form).
    alpha : (M,) array_like
        Modal weights of the attachment point (one per mode).
    drive_input : int
        Input of ``base`` kept as the drive-point force.
    attach_output : int
        Output of ``base`` at the attachment point (its row of ``c``).
    drive_residual : (ny,) array_like, optional
        Residual column of the drive input (default: ``base``'s own).

    Returns
    -------
    ModalModel
        ``ny`` outputs, 2 inputs.
    """
    if not isinstance(base, ModalModel):
        raise TypeError(f"base must be a ModalModel, got {type(base).__name__}")
    ny, nu = base.c.shape[0], base.b.shape[1]
    if int(drive_input) != drive_input or not 0 <= drive_input < nu:
        raise ValueError(f"drive_input must be an input index in 0..{nu - 1}, got {drive_input!r}")
    if int(attach_output) != attach_output or not 0 <= attach_output < ny:
        raise ValueError(f"attach_output must be an output index in 0..{ny - 1}, got {attach_output!r}")
    alpha = np.asarray(alpha, dtype=float)
    if alpha.shape != base.f.shape or not np.all(np.isfinite(alpha)):
        raise ValueError(f"alpha must hold one finite modal weight per mode ({base.f.size}), got shape {alpha.shape}")
    b = np.column_stack([base.b[:, drive_input], alpha * base.c[attach_output]])
    if drive_residual is None:
        r1 = base.residual[:, drive_input]
    else:
        r1 = np.asarray(drive_residual, dtype=float)
        if r1.shape != (ny,) or not np.all(np.isfinite(r1)):
            raise ValueError(f"drive_residual must hold {ny} finite values (one per output), got shape {r1.shape}")
    return ModalModel(f=base.f, zeta=base.zeta, c=base.c, b=b, residual=np.column_stack([r1, np.zeros(ny)]),
                      form=base.form)


def _modal_mdk(M, D, K):
    """Validated ``M, D, K``, the mass-normalised real modes and the modal damping diagonal."""
    M = as_finite_matrix(M, name="M").astype(float)
    n = M.shape[0]
    if M.shape != (n, n):
        raise ValueError(f"M must be square, got shape {M.shape}")
    D = as_finite_matrix(D, name="D", shape=(n, n)).astype(float)
    K = as_finite_matrix(K, name="K", shape=(n, n)).astype(float)
    for name, X in (("M", M), ("D", D), ("K", K)):
        if not np.allclose(X, X.T, rtol=1e-12, atol=1e-12 * max(float(np.max(np.abs(X))), 1e-300)):
            raise ValueError(f"{name} must be symmetric")
    try:
        lam, phi = sla.eigh(K, M)
    except np.linalg.LinAlgError:
        raise ValueError("M must be positive definite (the generalised eigenproblem K phi = lam M phi "
                         "failed)") from None
    if np.any(lam <= 0):
        raise ValueError(f"K must be positive definite: eigenvalue(s) {lam[lam <= 0]} give rigid-body or unstable "
                         "modes, which a modal model of eq. 5.1 (f > 0) cannot carry")
    return M, D, K, lam, phi, np.diag(phi.T @ D @ phi)


def real_mode_model(M: ArrayLike, D: ArrayLike, K: ArrayLike) -> ModalModel:
    """Real-mode (classically damped) model of ``M q'' + D q' + K q = f`` (eq. 5.1, 5.6).

    The mass-normalised modes ``Phi`` of ``K phi = lambda M phi``
    (:func:`scipy.linalg.eigh`) give ``c = Phi``, ``b = Phi^T``,
    ``f_m = sqrt(lambda_m)`` and, from the diagonal of the modal damping
    matrix, ``2 zeta_m f_m = (Phi^T D Phi)_mm``.  The off-diagonal terms of
    ``Phi^T D Phi`` (non-proportional damping) are dropped: the model is that
    of the structure with the damping matrix :func:`classical_damping_matrix`.
    Forces in at every degree of freedom, accelerations out (inertance).

    Parameters
    ----------
    M, D, K : (n, n) array_like
        Symmetric mass (positive definite), damping and stiffness (positive
        definite) matrices.

    Returns
    -------
    ModalModel
        ``n`` modes, ``n`` outputs, ``n`` inputs, no residual, modes in
        increasing frequency.

    Raises
    ------
    ValueError
        Non-square, non-symmetric or non-finite matrices, ``M`` not positive
        definite, or rigid-body modes.
    """
    _, _, _, lam, phi, Dmm = _modal_mdk(M, D, K)
    return ModalModel(f=np.sqrt(lam), zeta=Dmm / (2 * np.sqrt(lam)), c=phi, b=phi.T)


def classical_damping_matrix(M: ArrayLike, D: ArrayLike, K: ArrayLike) -> np.ndarray:
    """Damping matrix ``M Phi diag(Phi^T D Phi) Phi^T M`` with the modal off-diagonal terms dropped (5.6).

    The physical damping matrix whose structure :func:`real_mode_model`
    describes exactly (its modal damping matrix is the diagonal of
    ``Phi^T D Phi``): an independent M, D, K check of a real-mode model.

    Parameters
    ----------
    M, D, K : (n, n) array_like
        As :func:`real_mode_model`.

    Returns
    -------
    (n, n) array
    """
    M, _, _, _, phi, Dmm = _modal_mdk(M, D, K)
    return M @ phi @ np.diag(Dmm) @ phi.T @ M


def undamped_frequencies(M: ArrayLike, K: ArrayLike) -> np.ndarray:
    """Undamped natural frequencies ``sqrt(lambda)`` of ``K v = lambda M v`` (rad/s), increasing.

    The independent check of the modal frequencies of a lightly damped chain
    (Table 5.2: the printed frequencies of the modified structures are judged
    against these), from :func:`scipy.linalg.eigh` (eigenvalues only).

    Parameters
    ----------
    M, K : (n, n) array_like
        Symmetric mass (positive definite) and stiffness (positive
        semidefinite) matrices.

    Returns
    -------
    (n,) array

    Raises
    ------
    ValueError
        Non-square, mismatched or non-finite matrices, or ``M`` not positive
        definite.
    """
    M = as_finite_matrix(M, name="M")
    n = M.shape[0]
    if M.shape != (n, n):
        raise ValueError(f"M must be square, got shape {M.shape}")
    K = as_finite_matrix(K, name="K", shape=(n, n))
    try:
        lam = sla.eigh(K, M, eigvals_only=True)
    except np.linalg.LinAlgError:
        raise ValueError("M must be positive definite (the generalised eigenproblem failed)") from None
    return np.sqrt(lam)


def complex_mode_shapes(M: ArrayLike, D: ArrayLike, K: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Complex modes of ``M q'' + D q' + K q = 0``, each shape scaled to 1 at its largest entry (5.4).

    The eigenvectors of the first-order form ``[[0, I], [-M^-1 K, -M^-1 D]]``
    (:func:`numpy.linalg.eig`), one per pole with positive imaginary part,
    displacement part only, divided by its entry of largest modulus.  With
    proportional damping the shapes are real; the size of their imaginary
    parts measures how far a structure is from the real-mode model of
    eq. 5.1 (:func:`real_mode_model`).

    Parameters
    ----------
    M, D, K : (n, n) array_like
        Mass (invertible), damping and stiffness matrices.

    Returns
    -------
    poles : (m,) complex array
        The poles with positive imaginary part (unordered, as returned by
        ``eig``).
    shapes : (n, m) complex array
        The matching shapes, column ``k`` scaled so that its largest entry
        is 1.

    Raises
    ------
    ValueError
        Non-square, mismatched or non-finite matrices, or a singular ``M``.
    """
    M = as_finite_matrix(M, name="M")
    n = M.shape[0]
    if M.shape != (n, n):
        raise ValueError(f"M must be square, got shape {M.shape}")
    D = as_finite_matrix(D, name="D", shape=(n, n))
    K = as_finite_matrix(K, name="K", shape=(n, n))
    try:
        MiK, MiD = np.linalg.solve(M, K), np.linalg.solve(M, D)
    except np.linalg.LinAlgError:
        raise ValueError("M must be invertible") from None
    lam, V = np.linalg.eig(np.block([[np.zeros((n, n)), np.eye(n)], [-MiK, -MiD]]))
    keep = lam.imag > 0
    V = V[:n, keep]
    V = V / V[np.argmax(np.abs(V), axis=0), np.arange(V.shape[1])]
    return lam[keep], V


def with_actuator_input(model: ModalModel, actuator_poles: ArrayLike, gain: float = 1.0) -> ModalModel:
    """The model with one more input: a displacement-commanded actuator (eq. 5.2), not yet excited.

    The starting point of a staged identification (3.4.2, 6.4): the modes
    are fitted to the force inputs first, then a column with the actuator
    factor ``m s^2 / ((s + p1)(s + p2))`` of eq. 5.2 (e.g. a proof mass and
    its local displacement loop) is added with zero input weights and zero
    residual, to be fitted from there.  The modes, output weights and
    existing inputs are unchanged.

    Parameters
    ----------
    model : ModalModel
        Inertance model of the existing inputs.
    actuator_poles : (2,) array_like
        Starting poles ``(p1, p2)`` of the new input (real, or a conjugate
        pair).
    gain : float
        Starting actuator gain ``m`` of the new input.

    Returns
    -------
    ModalModel
        ``nu + 1`` inputs, the new one last and in ``actuator_inputs``.

    Raises
    ------
    TypeError
        ``model`` is not a :class:`ModalModel`.
    ValueError
        ``actuator_poles`` not two finite poles (checked by
        :class:`ModalModel`).
    """
    if not isinstance(model, ModalModel):
        raise TypeError(f"model must be a ModalModel, got {type(model).__name__}")
    p = np.asarray(actuator_poles)
    if p.shape != (2,):
        raise ValueError(f"actuator_poles must be the two poles (p1, p2) of the new input, got shape {p.shape}")
    M, nu = model.n_modes, model.nu
    poles = p[None, :] if model.actuator_poles is None else np.vstack([model.actuator_poles, p[None, :]])
    gains = None
    if model.actuator_gain is not None or gain != 1.0:
        old = np.ones(len(model.actuator_inputs)) if model.actuator_gain is None else model.actuator_gain
        gains = np.append(old, gain)
    return ModalModel(f=model.f, zeta=model.zeta, c=model.c, b=np.hstack([model.b, np.zeros((M, 1))]),
                      residual=np.hstack([model.residual, np.zeros((model.ny, 1))]), form=model.form,
                      actuator_inputs=tuple(model.actuator_inputs) + (nu,), actuator_gain=gains,
                      actuator_poles=poles)


def residue_norms(model: ModalModel, outputs: Sequence[int], input: int) -> np.ndarray:
    """How strongly one input drives each mode into a set of outputs: ``||c^(m)_outputs|| |b^(m)_input|``.

    The norm of the residue of mode ``m`` from ``input`` to ``outputs``
    (eq. 3.1): unlike ``c`` or ``b`` alone it does not depend on the
    normalisation of the mode's weights (5.3.1), so modes of one model can
    be compared by it (e.g. which modes proof mass 1 excites at
    accelerometers 4-6, 7.2.3).

    Parameters
    ----------
    model : ModalModel
    outputs : sequence of int
        Output channels.
    input : int
        Input channel.

    Returns
    -------
    (M,) array

    Raises
    ------
    ValueError
        Out-of-range channel indices.
    """
    o = np.asarray(outputs, dtype=int).ravel()
    if o.size == 0 or np.any((o < 0) | (o >= model.ny)):
        raise ValueError(f"outputs {list(o)} must be indices in 0..{model.ny - 1}")
    if not 0 <= int(input) < model.nu:
        raise ValueError(f"input {input} must be an index in 0..{model.nu - 1}")
    return np.linalg.norm(model.c[o], axis=0) * np.abs(model.b[:, int(input)])
