"""Assembly and modification of structures with LFTs (thesis Chapter 4).

Contents, in the order of the chapter:

* Spring-damper-mass (SDM) models (Section 4.3): :func:`sdm_block`
  (Fig. 4.2), :func:`sdm_chain` / :func:`chain_mdk` (eq. 4.2),
  :func:`mdk_statespace` (any ``M q'' + D q' + K q = B0 f``) and
  :func:`modal_properties`.
* Series assembly of SDM blocks by LFT feedback (Figs. 4.4-4.5, eq. 4.3):
  :func:`series_sdm_lft`.
* Modification by added mass, stiffness or damping (Figs. 4.6-4.7,
  eqs. 4.4-4.5): :func:`modify`, :func:`add_mass`, :func:`add_stiffness`,
  :func:`add_damping`.
* The plate on a beam (Section 4.4.1, eqs. 4.6-4.10, Fig. 4.9):
  :func:`plate_on_beam`; mass added off the centre of gravity (eq. 4.11,
  Fig. 4.10): :func:`add_mass_off_cg`.
* Connection of two structures by constraints (Section 4.4.3, Figs.
  4.11-4.13, eq. 4.12): :func:`connect`, :func:`connect_lft`,
  :func:`remove_dropped_modes`, the direct reference :func:`join_mdk`, and
  :func:`interface_system` (joint through an interface element, for
  flexible/uncertain docking).

Conventions
-----------
*Ports.*  An attachment point ("port") of a system is named by the indices
of its input channels (forces, one per direction of motion) and of its
output channels (sensors in the *same* directions, with the same gain,
colocated with the forces), see :class:`Port`.  ``Port(inputs=(2,),
outputs=(5,))`` is a one-direction attachment at input 2 / output 5;
``Port((0, 1, 2), (3, 4, 5))`` is a three-direction one, input ``k`` and
output ``k`` of the lists belonging to the same direction.

*Output ordering of the SDM models.*  ``outputs`` is a tuple of quantity
names out of ``("displacement", "velocity", "acceleration")``; the outputs
of the model are grouped by quantity in that order, and within a quantity
by mass/degree of freedom: for ``n`` masses and the default
``outputs=("displacement", "velocity", "acceleration")`` the outputs are
``(x_1..x_n, v_1..v_n, a_1..a_n)``.  Inputs are the forces ``f_1..f_n`` at
every mass.  States are ``(x_1..x_n, v_1..v_n)`` for the directly built
models (for one mass this is exactly Fig. 4.2).

All functions return python-control :class:`control.StateSpace` objects
(or FRD arrays where noted) and never need the physical parameters of an
identified model beyond what the chapter says must be identified.
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import numpy.typing as npt
import scipy.linalg as sla
import control

from .validation import as_finite_matrix, as_frd_array
from .lft import DEFAULT_COND_LIMIT, feedback_static, relative_condition
from .systems import channel_indices, make_ss, norm2, ss_matrices

__all__ = [
    "OUTPUT_KINDS",
    "Port",
    "port_indices",
    "non_port_channels",
    "mdk_statespace",
    "chain_mdk",
    "sdm_block",
    "sdm_chain",
    "modal_properties",
    "series_sdm_lft",
    "modify",
    "add_mass",
    "add_stiffness",
    "add_damping",
    "plate_on_beam",
    "plate_cg_port",
    "plate_frf_eq_4_10",
    "add_mass_off_cg",
    "connect",
    "connect_lft",
    "interface_system",
    "remove_dropped_modes",
    "join_mdk",
    "similar_realisations",
]

#: Quantities an SDM output may measure (Fig. 4.2).
OUTPUT_KINDS = ("displacement", "velocity", "acceleration")
_DEFAULT_OUTPUTS = OUTPUT_KINDS


class Port(NamedTuple):
    """Attachment point of a system: colocated force inputs and sensor outputs.

    Attributes
    ----------
    inputs : tuple of int
        Input-channel indices (forces, one per direction of motion).
    outputs : tuple of int
        Output-channel indices (sensors in the same directions and with the
        same gain as the forces in ``inputs``; entry ``k`` of both belongs to
        direction ``k``).
    """

    inputs: tuple
    outputs: tuple


def port_indices(port: Port | tuple, sys: control.StateSpace | np.ndarray,
                 name: str = "port") -> tuple[np.ndarray, np.ndarray]:
    """Validate an attachment port against a system (Section 4.4.3, Fig. 4.11).

    Parameters
    ----------
    port : Port or (inputs, outputs)
        Colocated force inputs and sensor outputs, one per direction.
    sys : control.StateSpace or ndarray (nf, ny, nu)
        The system (or its FRD) the port belongs to.
    name : str
        Argument name for the error messages.

    Returns
    -------
    inputs, outputs : ndarray of int
        The port's channel indices (same length).

    Raises
    ------
    ValueError
        Malformed, empty, out-of-range or repeated channels, or different
        numbers of inputs and outputs.
    """
    if isinstance(port, Port):
        ins, outs = port.inputs, port.outputs
    else:
        try:
            ins, outs = port
        except (TypeError, ValueError):
            raise ValueError(
                f"{name} must be Port(inputs, outputs) or a pair (inputs, outputs) "
                f"of channel indices, got {port!r}"
            ) from None
    if isinstance(sys, np.ndarray):
        p, m = sys.shape[1], sys.shape[2]
    else:
        p, m = sys.noutputs, sys.ninputs
    ins = channel_indices(ins, m, f"{name}.inputs", "inputs")
    outs = channel_indices(outs, p, f"{name}.outputs", "outputs")
    if ins.size == 0:
        raise ValueError(f"{name} is empty: give at least one input and output channel")
    if ins.size != outs.size:
        raise ValueError(
            f"{name} has {ins.size} input channels but {outs.size} output channels: "
            "each direction of motion needs one force input and one colocated sensor"
        )
    if np.unique(ins).size != ins.size or np.unique(outs).size != outs.size:
        raise ValueError(f"{name} repeats a channel: inputs={ins.tolist()}, outputs={outs.tolist()}")
    return ins, outs


def _check_outputs(outputs):
    if isinstance(outputs, str):
        outputs = (outputs,)
    outputs = tuple(outputs)
    if not outputs:
        raise ValueError(f"outputs is empty: choose from {OUTPUT_KINDS}")
    for o in outputs:
        if o not in OUTPUT_KINDS:
            raise ValueError(f"unknown output quantity {o!r}: choose from {OUTPUT_KINDS}")
    if len(set(outputs)) != len(outputs):
        raise ValueError(f"outputs repeats a quantity: {outputs}")
    return outputs


# ---------------------------------------------------------------------------
# spring-damper-mass models (Section 4.3)
# ---------------------------------------------------------------------------
def mdk_statespace(M: npt.ArrayLike, D: npt.ArrayLike, K: npt.ArrayLike, force_map: npt.ArrayLike | None = None,
                   sensor_map: npt.ArrayLike | None = None,
                   outputs: Sequence[str] = _DEFAULT_OUTPUTS) -> control.StateSpace:
    """State space of ``M q'' + D q' + K q = B0 f`` with sensors ``C0 q``.

    Parameters
    ----------
    M, D, K : array_like, shape (n, n)
        Mass (symmetric positive definite), damping and stiffness matrices.
    force_map : array_like, shape (n, m), optional
        ``B0``: generalised forces produced by the ``m`` inputs (default
        identity: a force at every degree of freedom).
    sensor_map : array_like, shape (r, n), optional
        ``C0``: sensed combinations of the degrees of freedom (default
        identity).
    outputs : tuple of str
        Quantities sensed, out of ``OUTPUT_KINDS``; outputs are grouped by
        quantity in this order, ``C0 q`` / ``C0 q'`` / ``C0 q''``.  Signal
        labels are ``f[j]`` for inputs and ``x[i]``, ``v[i]``, ``a[i]`` for
        outputs (``i`` = sensor / degree-of-freedom index, from 0).

    Returns
    -------
    control.StateSpace
        State ``(q, q')``; ``A = [[0, I], [-M^-1 K, -M^-1 D]]``,
        ``B = [[0], [M^-1 B0]]``; the acceleration rows are
        ``C0 [-M^-1 K, -M^-1 D]`` with feedthrough ``C0 M^-1 B0`` (Fig. 4.2
        for one degree of freedom).
    """
    M = as_finite_matrix(np.asarray(M, dtype=float), "M")
    n = M.shape[0]
    if M.shape != (n, n):
        raise ValueError(f"M must be square, got shape {M.shape}")
    D = as_finite_matrix(np.asarray(D, dtype=float), "D", shape=(n, n))
    K = as_finite_matrix(np.asarray(K, dtype=float), "K", shape=(n, n))
    if not np.allclose(M, M.T, rtol=1e-12, atol=0):
        raise ValueError("mass matrix M is not symmetric")
    try:
        np.linalg.cholesky(M)
    except np.linalg.LinAlgError:
        raise ValueError("mass matrix M is not positive definite (every mass must be > 0)") from None
    B0 = np.eye(n) if force_map is None else as_finite_matrix(
        np.asarray(force_map, dtype=float), "force_map", shape=(n, None))
    C0 = np.eye(n) if sensor_map is None else as_finite_matrix(
        np.asarray(sensor_map, dtype=float), "sensor_map", shape=(None, n))
    outputs = _check_outputs(outputs)
    MinvK = np.linalg.solve(M, K)
    MinvD = np.linalg.solve(M, D)
    MinvB = np.linalg.solve(M, B0)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-MinvK, -MinvD]])
    B = np.vstack([np.zeros((n, B0.shape[1])), MinvB])
    Cs, Ds = [], []
    r, m = C0.shape[0], B0.shape[1]
    for o in outputs:
        if o == "displacement":
            Cs.append(np.hstack([C0, np.zeros((r, n))]))
            Ds.append(np.zeros((r, m)))
        elif o == "velocity":
            Cs.append(np.hstack([np.zeros((r, n)), C0]))
            Ds.append(np.zeros((r, m)))
        else:
            Cs.append(C0 @ np.hstack([-MinvK, -MinvD]))
            Ds.append(C0 @ MinvB)
    sym = {"displacement": "x", "velocity": "v", "acceleration": "a"}
    labels = [f"{sym[o]}[{i}]" for o in outputs for i in range(r)]
    return make_ss(A, B, np.vstack(Cs), np.vstack(Ds), 0,
                    inputs=[f"f[{j}]" for j in range(m)], outputs=labels)


def _sdm_params(m, d, k):
    m = np.atleast_1d(np.asarray(m, dtype=float))
    d = np.atleast_1d(np.asarray(d, dtype=float))
    k = np.atleast_1d(np.asarray(k, dtype=float))
    if m.ndim != 1 or not (m.shape == d.shape == k.shape):
        raise ValueError(
            f"m, d, k must be 1-D sequences of equal length, got lengths "
            f"{m.shape}, {d.shape}, {k.shape}"
        )
    for name, v in (("m", m), ("d", d), ("k", k)):
        if not np.all(np.isfinite(v)):
            raise ValueError(f"{name} contains NaN or inf")
    if np.any(m <= 0):
        raise ValueError(f"every mass must be > 0, got m={m.tolist()}")
    if np.any(d < 0):
        raise ValueError(f"damping must be >= 0, got d={d.tolist()}")
    if np.any(k < 0):
        raise ValueError(f"stiffness must be >= 0, got k={k.tolist()}")
    return m, d, k


def chain_mdk(m: npt.ArrayLike, d: npt.ArrayLike, k: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mass, damping and stiffness matrices of a grounded SDM chain (eq. 4.2).

    Mass ``i`` is tied to mass ``i-1`` by spring ``k[i]`` and damper ``d[i]``;
    mass 0 is tied to the ground by ``k[0]``, ``d[0]``.

    Returns
    -------
    M, D, K : ndarray, shape (n, n)
    """
    m, d, k = _sdm_params(m, d, k)
    n = m.size
    M = np.diag(m)
    D = np.zeros((n, n))
    K = np.zeros((n, n))
    for i in range(n):
        D[i, i] += d[i]
        K[i, i] += k[i]
        if i > 0:
            for X, c in ((D, d[i]), (K, k[i])):
                X[i - 1, i - 1] += c
                X[i - 1, i] -= c
                X[i, i - 1] -= c
    return M, D, K


def sdm_block(m: float, d: float, k: float, outputs: Sequence[str] = _DEFAULT_OUTPUTS) -> control.StateSpace:
    """Single spring-damper-mass system ``m x'' + d x' + k x = f`` (Fig. 4.2).

    Parameters
    ----------
    m : float
        Mass, > 0.
    d, k : float
        Damping and stiffness to ground, >= 0.
    outputs : tuple of str
        Default ``("displacement", "velocity", "acceleration")`` as in
        Fig. 4.2.

    Returns
    -------
    control.StateSpace
        State ``(x, x')``, one input ``f``,
        ``A = [[0, 1], [-k/m, -d/m]]``, ``B = [0, 1/m]^T``.
    """
    for name, v in (("m", m), ("d", d), ("k", k)):
        if np.ndim(v) != 0:
            raise ValueError(f"sdm_block takes scalar {name}, got shape {np.shape(v)}")
    M, D, K = chain_mdk([m], [d], [k])
    return mdk_statespace(M, D, K, outputs=outputs)


def sdm_chain(m: npt.ArrayLike, d: npt.ArrayLike, k: npt.ArrayLike,
              outputs: Sequence[str] = _DEFAULT_OUTPUTS) -> control.StateSpace:
    """Grounded chain of SDM systems built from its equations of motion (eq. 4.2).

    Parameters
    ----------
    m, d, k : sequence of float, length n
        ``k[0]``, ``d[0]`` tie mass 0 to the ground, ``k[i]``, ``d[i]`` tie
        mass ``i`` to mass ``i-1``.  Table 5.1's structure I is
        ``m=(1, 2), d=(0.001, 0.002), k=(1, 3)``.
    outputs : tuple of str
        Quantities sensed at every mass; outputs are grouped by quantity
        (module docstring), e.g. ``(x_1..x_n, v_1..v_n, a_1..a_n)``.

    Returns
    -------
    control.StateSpace
        Inputs: forces ``f_1..f_n``; state ``(x_1..x_n, v_1..v_n)``.
    """
    return mdk_statespace(*chain_mdk(m, d, k), outputs=outputs)


def modal_properties(sys: control.StateSpace, include_real: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Natural frequencies (rad/s) and damping ratios from the eigenvalues of A.

    Each complex-conjugate pair ``lambda = -zeta w +- j w sqrt(1 - zeta^2)``
    gives one mode with ``w = |lambda|`` and ``zeta = -Re(lambda)/|lambda|``.

    Parameters
    ----------
    sys : control.StateSpace or array_like
        System (its ``A`` matrix is used) or a square ``A`` matrix.
    include_real : bool
        Real eigenvalues (overdamped motion, rigid-body or constraint modes
        at 0) are ignored by default; with ``True`` each one is returned as
        an entry with ``w = |lambda|`` and ``zeta = -sign(lambda)``
        (``nan`` for ``lambda = 0``).

    Returns
    -------
    omega, zeta : ndarray
        Sorted by increasing ``omega``.
    """
    if isinstance(sys, control.StateSpace):
        A = ss_matrices(sys)[0]
    else:
        A = as_finite_matrix(np.asarray(sys, dtype=float), "A")
        if A.shape[0] != A.shape[1]:
            raise ValueError(f"A must be square, got shape {A.shape}")
    lam = np.linalg.eigvals(A) if A.size else np.zeros(0, complex)
    scale = max(1.0, np.max(np.abs(lam)) if lam.size else 1.0)
    tol = 1e-10 * scale
    cplx = lam[lam.imag > tol]
    w = np.abs(cplx)
    z = -cplx.real / w
    if include_real:
        real = lam[np.abs(lam.imag) <= tol].real
        wr = np.abs(real)
        with np.errstate(invalid="ignore"):
            zr = np.where(real == 0, np.nan, -np.sign(real))
        w = np.concatenate([w, wr])
        z = np.concatenate([z, zr])
    order = np.argsort(w, kind="stable")
    return w[order], z[order]


# ---------------------------------------------------------------------------
# series assembly by LFT (Figs. 4.4-4.5, eq. 4.3)
# ---------------------------------------------------------------------------
def series_sdm_lft(blocks: Sequence[tuple[float, float, float]], couplings: Sequence | None = None,
                   outputs: Sequence[str] = _DEFAULT_OUTPUTS,
                   cond_limit: float = DEFAULT_COND_LIMIT) -> control.StateSpace:
    """Chain of SDM blocks assembled by LFT feedback (Figs. 4.4-4.5, eq. 4.3).

    Each block is an isolated SDM system whose spring and damper to "ground"
    are, in the chain, the connection to the previous block.  Moving the
    coupling forces to the right-hand side (eq. 4.3),

    .. math::

        m_{i-1}\\ddot x_{i-1} + d_{i-1}\\dot x_{i-1} + k_{i-1}x_{i-1}
            = f_{i-1} - k_i(x_{i-1} - x_i) - d_i(\\dot x_{i-1} - \\dot x_i) + \\dots

        m_i\\ddot x_i + d_i\\dot x_i + k_i x_i = f_i + k_i x_{i-1} + d_i \\dot x_{i-1} + \\dots

    so the blocks are joined by a static lower LFT block acting from the
    displacement/velocity outputs to the force inputs (the element of
    Fig. 4.5 repeated).  Note: the printed eq. (4.3) has
    ``-k_2 x_1 - d_2 x_1'`` on the right of the second equation; the sign
    that follows from eq. (4.2) (and that is used here) is ``+``.

    Parameters
    ----------
    blocks : sequence
        Each item either an ``(m, d, k)`` triple or a one-input StateSpace
        whose outputs are ``(x, x', x'')`` in the order of Fig. 4.2 (any
        internal realisation, e.g. an identified one).
    couplings : sequence of (k, d), length len(blocks) - 1, optional
        Spring and damper between block ``i-1`` and block ``i``
        (``couplings[i-1]``).  Default (only when every block is a triple):
        block ``i``'s own ``(k_i, d_i)``, i.e. the chain of :func:`sdm_chain`.
    outputs : tuple of str
        As in :func:`sdm_chain` (grouped by quantity).

    Returns
    -------
    control.StateSpace
        Inputs ``f_1..f_n``; outputs as :func:`sdm_chain`; state is the
        concatenation of the block states.  Same transfer functions as
        ``sdm_chain(m, d, k)``.
    """
    outputs = _check_outputs(outputs)
    blocks = list(blocks)
    if not blocks:
        raise ValueError("blocks is empty: give at least one SDM block")
    systems, own = [], []
    for i, b in enumerate(blocks):
        if isinstance(b, control.StateSpace):
            if b.ninputs != 1 or b.noutputs != 3:
                raise ValueError(
                    f"block {i} must have 1 input (force) and 3 outputs (x, x', x''), "
                    f"got {b.ninputs} inputs and {b.noutputs} outputs"
                )
            systems.append(b)
            own.append(None)
        else:
            try:
                m, d, k = b
            except (TypeError, ValueError):
                raise ValueError(f"block {i} must be an (m, d, k) triple or a StateSpace, got {b!r}") from None
            systems.append(sdm_block(m, d, k))
            own.append((float(k), float(d)))
    n = len(systems)
    if couplings is None:
        if any(o is None for o in own[1:]):
            raise ValueError("couplings must be given when blocks are StateSpace models")
        couplings = own[1:]
    couplings = [tuple(map(float, c)) for c in couplings]
    if len(couplings) != n - 1:
        raise ValueError(f"{n} blocks need {n - 1} couplings, got {len(couplings)}")
    for i, (kc, dc) in enumerate(couplings):
        if not (np.isfinite(kc) and np.isfinite(dc)) or kc < 0 or dc < 0:
            raise ValueError(f"coupling {i} must have finite k >= 0, d >= 0, got {(kc, dc)}")
    G = control.append(*systems) if n > 1 else systems[0]
    # outputs of G: block i -> (3i: x, 3i+1: v, 3i+2: a); inputs: f_i
    xs, vs = 3 * np.arange(n), 3 * np.arange(n) + 1
    F = np.zeros((n, 2 * n))  # rows: forces, columns: (x_0..x_n-1, v_0..v_n-1)
    for i in range(1, n):
        kc, dc = couplings[i - 1]
        F[i - 1, i - 1] -= kc
        F[i - 1, i] += kc
        F[i - 1, n + i - 1] -= dc
        F[i - 1, n + i] += dc
        F[i, i - 1] += kc
        F[i, n + i - 1] += dc
    Gc = feedback_static(G, F, np.r_[xs, vs], np.arange(n), cond_limit=cond_limit)
    sel = np.concatenate([3 * np.arange(n) + OUTPUT_KINDS.index(o) for o in outputs])
    A, B, C, D = ss_matrices(Gc)
    return make_ss(A, B, C[sel], D[sel])


# ---------------------------------------------------------------------------
# modification by added elements (Figs. 4.6-4.7, eqs. 4.4-4.5, 4.11)
# ---------------------------------------------------------------------------
def _element_matrix(value, n, name, strict):
    """Scalar -> value * I_n; matrix -> checked symmetric PSD (PD if strict)."""
    if np.ndim(value) == 0:
        v = float(value)
        if not np.isfinite(v):
            raise ValueError(f"{name} must be finite, got {value!r}")
        if strict and v <= 0:
            raise ValueError(f"{name} must be > 0, got {v!r}")
        if not strict and v < 0:
            raise ValueError(f"{name} must be >= 0, got {v!r}")
        return v * np.eye(n)
    Z = as_finite_matrix(np.asarray(value, dtype=float), name, shape=(n, n))
    if not np.allclose(Z, Z.T, rtol=1e-12, atol=1e-14 * np.abs(Z).max()):
        raise ValueError(f"{name} matrix must be symmetric")
    ev = np.linalg.eigvalsh(Z)
    lim = 1e-12 * max(1.0, np.abs(ev).max())
    if strict and ev.min() <= lim:
        raise ValueError(f"{name} matrix must be positive definite (smallest eigenvalue {ev.min():.3g})")
    if not strict and ev.min() < -lim:
        raise ValueError(f"{name} matrix must be positive semidefinite (smallest eigenvalue {ev.min():.3g})")
    return Z


def modify(P: control.StateSpace | np.ndarray, Z: npt.ArrayLike | control.StateSpace, port: Port | tuple,
           geometry: npt.ArrayLike | None = None,
           cond_limit: float = DEFAULT_COND_LIMIT) -> control.StateSpace | np.ndarray:
    """Structural modification by LFT: ``F_l(P_aug, -Z)`` (Figs. 4.6-4.7).

    The element with "impedance" matrix ``Z`` (a mass matrix on acceleration
    outputs, a stiffness matrix on displacement outputs, a damping matrix on
    velocity outputs) is attached at ``port``: the sensed motion of the
    attachment point is fed through ``-Z`` back into the colocated force
    inputs, eq. (4.5): ``m x'' + d x' + k x = f - m_2 x''``.

    Parameters
    ----------
    P : control.StateSpace or ndarray (nf, ny, nu)
        System (any realisation, or FRD).
    Z : ndarray, shape (n_pt, n_pt)
        Element matrix in the coordinates of the attachment point.
    port : Port or (inputs, outputs)
        Attachment channels of ``P`` (``n_port`` directions).
    geometry : array_like, shape (n_pt, n_port), optional
        ``T``: motion of the attachment point = ``T`` times the motion
        sensed at the port, and the point's forces act on the port through
        ``T^T`` (eq. 4.11: ``C_2 = T C_port``, ``B_2 = B_port T^T``).
        Default identity.

    Returns
    -------
    Same representation as ``P``, same channels (the port channels are kept).
    """
    ins, outs = port_indices(port, P)
    n = ins.size
    T = np.eye(n) if geometry is None else as_finite_matrix(
        np.asarray(geometry, dtype=float), "geometry", shape=(None, n))
    Z = as_finite_matrix(np.asarray(Z, dtype=float), "Z", shape=(T.shape[0], T.shape[0]))
    F = -(T.T @ Z @ T)
    return feedback_static(P, F, outs, ins, cond_limit=cond_limit)


def add_mass(P: control.StateSpace | np.ndarray, mass: npt.ArrayLike, port: Port | tuple,
             geometry: npt.ArrayLike | None = None,
             cond_limit: float = DEFAULT_COND_LIMIT) -> control.StateSpace | np.ndarray:
    """Add a mass at an acceleration/force port (eqs. 4.4-4.5, Figs. 4.6-4.7).

    The lower LFT block is ``-m I_n`` (or ``-M_added``), placed between the
    acceleration outputs and the force inputs of ``port``.

    Parameters
    ----------
    P : control.StateSpace or ndarray (nf, ny, nu)
        Force-input / acceleration-output system (any realisation).
    mass : float or ndarray (n, n)
        Added mass (> 0) or symmetric positive definite mass matrix.
    port : Port or (inputs, outputs)
        Force inputs and colocated acceleration outputs at the attachment.
    geometry : array_like, optional
        See :func:`modify` (used by :func:`add_mass_off_cg`).

    Raises
    ------
    ValueError
        Zero or negative mass, non-positive-definite mass matrix, bad port.

    Notes
    -----
    On FRD data this is Fig. 5.1, ``T_mod = T_ij + [T_ix T_iy] (-m I)
    (I - T_xx (-m I))^-1 [T_xj; T_yj]`` (the printed figure repeats
    ``T_yj`` in the last factor: a typo).
    """
    ins, _ = port_indices(port, P)
    npt = ins.size if geometry is None else np.atleast_2d(np.asarray(geometry)).shape[0]
    Z = _element_matrix(mass, npt, "mass", strict=True)
    return modify(P, Z, port, geometry=geometry, cond_limit=cond_limit)


def add_stiffness(P: control.StateSpace | np.ndarray, stiffness: npt.ArrayLike, port: Port | tuple,
                  geometry: npt.ArrayLike | None = None,
                  cond_limit: float = DEFAULT_COND_LIMIT) -> control.StateSpace | np.ndarray:
    """Add a spring at a displacement/force port (Section 4.3, "replacing x'' and m_2 by x and k_2").

    ``stiffness`` is a scalar ``k > 0`` (spring to ground in every direction
    of the port) or a symmetric positive semidefinite matrix, e.g.
    ``k [[1, -1], [-1, 1]]`` for a spring between the two points of a
    two-channel port (Section 4.4.2: the outputs are then the displacements
    of the two points).  ``P`` must have displacement outputs at the port.
    """
    ins, _ = port_indices(port, P)
    npt = ins.size if geometry is None else np.atleast_2d(np.asarray(geometry)).shape[0]
    Z = _element_matrix(stiffness, npt, "stiffness", strict=np.ndim(stiffness) == 0)
    return modify(P, Z, port, geometry=geometry, cond_limit=cond_limit)


def add_damping(P: control.StateSpace | np.ndarray, damping: npt.ArrayLike, port: Port | tuple,
                geometry: npt.ArrayLike | None = None,
                cond_limit: float = DEFAULT_COND_LIMIT) -> control.StateSpace | np.ndarray:
    """Add a damper at a velocity/force port (as :func:`add_stiffness` with velocities)."""
    ins, _ = port_indices(port, P)
    npt = ins.size if geometry is None else np.atleast_2d(np.asarray(geometry)).shape[0]
    Z = _element_matrix(damping, npt, "damping", strict=np.ndim(damping) == 0)
    return modify(P, Z, port, geometry=geometry, cond_limit=cond_limit)


# ---------------------------------------------------------------------------
# plate on a beam (Section 4.4.1-4.4.2)
# ---------------------------------------------------------------------------
def _triples(items, name):
    arr = np.asarray(items, dtype=float)
    if arr.ndim == 1 and arr.size == 3:
        arr = arr[None]
    if arr.ndim != 2 or arr.shape[1] != 3 or arr.shape[0] == 0:
        raise ValueError(f"{name} must be a sequence of (r, phi, theta) triples, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or inf")
    if np.any(arr[:, 0] < 0):
        raise ValueError(f"{name}: radii r must be >= 0, got {arr[:, 0].tolist()}")
    return arr


def plate_on_beam(mass: float, inertia: float, stiffness: Sequence, damping: Sequence, sensors: Sequence,
                  actuators: Sequence, cg_channels: bool = False, radial_tol: float = 1e-6) -> control.StateSpace:
    """Plate at the end of a massless beam with off-c.g. accelerometers (eqs. 4.6-4.10, Fig. 4.9).

    Three motions of the c.g. (``x_cg``, ``y_cg``, ``phi_cg``), one mode each
    (eq. 4.8).  Accelerometer ``i`` at radius ``r_i``, angle ``phi_i`` with
    axis at ``theta_i`` senses (eq. 4.7, linearised)
    ``a_i = x'' cos theta_i + y'' sin theta_i + r_i phi'' sin(theta_i - phi_i)
    - r_i phi'^2 cos(theta_i - phi_i)``.  The last term is quadratic; the
    model is linear only if condition (ii) of Section 4.4.1 holds,
    ``theta_i - phi_i = (2k+1) pi/2`` (sensor orthogonal to its radius), and
    then the transfer functions are eq. (4.10).  Actuator ``j`` at
    ``(r_j, phi_j)`` pushing along ``theta_j`` applies
    ``(cos theta_j, sin theta_j, r_j sin(theta_j - phi_j)) f_j`` to the c.g.

    Parameters
    ----------
    mass : float or (float, float)
        Plate mass ``M`` (or ``(M_x, M_y)``), > 0.
    inertia : float
        Moment of inertia ``I_r`` about the beam axis, > 0.
    stiffness, damping : (float, float, float)
        ``(K_x, K_y, K_r)`` and ``(D_x, D_y, D_r)``.
    sensors, actuators : sequence of (r, phi, theta)
        Accelerometer and actuator geometry (angles in rad from the x-axis).
    cg_channels : bool
        Append three artificial c.g. channels: inputs ``(f_x, f_y, tau)`` at
        the c.g. and outputs ``(x_cg'', y_cg'', phi_cg'')``.  The c.g. port is
        :func:`plate_cg_port` ``(len(sensors), len(actuators))``; needed for
        :func:`add_mass_off_cg`.
    radial_tol : float
        Tolerance on ``|cos(theta_i - phi_i)|`` for condition (ii).

    Returns
    -------
    control.StateSpace
        State ``(x, y, phi, x', y', phi')``; inputs: actuator forces
        (then c.g. channels); outputs: accelerometers (then c.g. channels).
        The feedthrough is ``D_ij = cos t_i cos t_j / M_x + sin t_i sin t_j /
        M_y + r_i s_i r_j s_j / I_r`` (``s = sin(theta - phi)``).

    Raises
    ------
    ValueError
        A sensor violates condition (ii) (message names the sensor), or bad
        parameters.

    Notes
    -----
    The printed Fig. 4.9 is garbled in the text (e.g. ``-1/D_x`` for the
    (1, 2) entry of the x block, ``K_r/M_y``, ``T_r`` for ``I_r``,
    ``D_x/T_r`` in the torsion row of C, and ``sin(theta_i - phi_j)`` in D);
    the model here is derived from eqs. (4.8) and (4.10): A is block
    diagonal with ``[[0, 1], [-K/M, -D/M]]`` per direction.
    """
    Mx, My = (float(mass), float(mass)) if np.ndim(mass) == 0 else tuple(map(float, mass))
    Ir = float(inertia)
    Ks = np.asarray(stiffness, dtype=float).reshape(-1)
    Ds = np.asarray(damping, dtype=float).reshape(-1)
    if Ks.size != 3 or Ds.size != 3:
        raise ValueError("stiffness and damping must be (x, y, rotation) triples")
    if min(Mx, My, Ir) <= 0 or not np.all(np.isfinite([Mx, My, Ir])):
        raise ValueError(f"plate mass and inertia must be finite and > 0, got M=({Mx}, {My}), I_r={Ir}")
    S = _triples(sensors, "sensors")
    Aj = _triples(actuators, "actuators")
    for i, (r, phi, th) in enumerate(S):
        c = np.cos(th - phi)
        if r > 0 and abs(c) > radial_tol:
            raise ValueError(
                f"sensor {i} violates condition (ii) of Section 4.4.1: theta - phi = "
                f"{th - phi:.6g} rad is not an odd multiple of pi/2 (cos = {c:.3g}), so "
                f"it senses the radial acceleration r phi'^2 cos(theta - phi), the "
                "quadratic term of eq. (4.9); no linear model exists for it"
            )
    C0 = np.column_stack([np.cos(S[:, 2]), np.sin(S[:, 2]), S[:, 0] * np.sin(S[:, 2] - S[:, 1])])
    B0 = np.vstack([np.cos(Aj[:, 2]), np.sin(Aj[:, 2]), Aj[:, 0] * np.sin(Aj[:, 2] - Aj[:, 1])])
    if cg_channels:
        C0 = np.vstack([C0, np.eye(3)])
        B0 = np.hstack([B0, np.eye(3)])
    M = np.diag([Mx, My, Ir])
    return mdk_statespace(M, np.diag(Ds), np.diag(Ks), force_map=B0, sensor_map=C0,
                          outputs=("acceleration",))


def plate_frf_eq_4_10(omega: npt.ArrayLike, mass: float, inertia: float, stiffness: Sequence, damping: Sequence,
                      sensors: Sequence, actuators: Sequence) -> np.ndarray:
    """Accelerometer/actuator FRFs of the plate written directly from eq. (4.10).

    ``T_ij(s) = cos t_i cos t_j s^2 / (M_x s^2 + D_x s + K_x)
    + sin t_i sin t_j s^2 / (M_y s^2 + D_y s + K_y)
    + r_i sin(t_i - p_i) r_j sin(t_j - p_j) s^2 / (I_r s^2 + D_r s + K_r)``,
    evaluated at ``s = j omega``.  This is the frequency-domain statement of
    the thesis, independent of any state-space realisation: it is the check
    of :func:`plate_on_beam` (Fig. 4.9) and of :func:`add_mass_off_cg`.

    Parameters are as in :func:`plate_on_beam`; condition (ii) is assumed
    (eq. 4.10 holds only then) and checked by :func:`plate_on_beam`.

    Returns
    -------
    ndarray, shape (nf, n_sensors, n_actuators)
    """
    from .validation import as_frequency_grid

    w = as_frequency_grid(omega)
    Mx, My = (float(mass), float(mass)) if np.ndim(mass) == 0 else tuple(map(float, mass))
    Ks = np.asarray(stiffness, dtype=float).reshape(3)
    Ds = np.asarray(damping, dtype=float).reshape(3)
    S = _triples(sensors, "sensors")
    Aj = _triples(actuators, "actuators")
    s = 1j * w
    out = np.zeros((w.size, len(S), len(Aj)), dtype=complex)
    gi = [np.cos(S[:, 2]), np.sin(S[:, 2]), S[:, 0] * np.sin(S[:, 2] - S[:, 1])]
    gj = [np.cos(Aj[:, 2]), np.sin(Aj[:, 2]), Aj[:, 0] * np.sin(Aj[:, 2] - Aj[:, 1])]
    for q, inert in enumerate((Mx, My, float(inertia))):
        h = s**2 / (inert * s**2 + Ds[q] * s + Ks[q])
        out += h[:, None, None] * np.outer(gi[q], gj[q])[None]
    return out


def plate_cg_port(n_sensors: int, n_actuators: int) -> Port:
    """Port of the artificial c.g. channels of ``plate_on_beam(..., cg_channels=True)``."""
    return Port(inputs=tuple(range(n_actuators, n_actuators + 3)),
                outputs=tuple(range(n_sensors, n_sensors + 3)))


def add_mass_off_cg(P: control.StateSpace | np.ndarray, m2: float, r_bar: float, cg_port: Port | tuple,
                    psi: float | None = None,
                    cond_limit: float = DEFAULT_COND_LIMIT) -> control.StateSpace | np.ndarray:
    """Add a mass ``m2`` at distance ``r_bar`` from the c.g. of a plate (eq. 4.11, Fig. 4.10).

    Parameters
    ----------
    P : control.StateSpace or ndarray (nf, ny, nu)
        Plate model with c.g. force/acceleration channels (``x, y, phi``).
    m2 : float
        Added mass, > 0.
    r_bar : float
        Distance of the mass from the c.g., >= 0.
    cg_port : Port
        The three c.g. channels (:func:`plate_cg_port`).
    psi : float, optional
        Angle of the mass position from the x-axis.

        * ``None`` (thesis, eq. 4.11): the attachment "directions" are
          ``(x, y, r_bar phi)``: ``C_2`` = rows ``x''``, ``y''``,
          ``r_bar phi''``, ``B_2`` = columns ``f_x``, ``f_y``, ``r_bar tau``,
          lower block ``-m2 I_3``.  This adds ``m2`` to both translations
          and ``m2 r_bar^2`` to ``I_r`` but no translation/rotation coupling
          (exact for a mass distributed symmetrically about the axis, or if
          the coupling is negligible, Section 4.4.4).
        * a float: exact rigid point mass at ``(r_bar, psi)``, whose
          acceleration is ``(x'' - r_bar sin psi phi'', y'' + r_bar cos psi
          phi'')``: lower block ``-m2 I_2`` with that geometry (adds the
          coupling terms ``-+ m2 r_bar sin/cos psi``).

    Returns
    -------
    Same representation as ``P``.
    """
    if np.ndim(r_bar) != 0 or not np.isfinite(r_bar) or r_bar < 0:
        raise ValueError(f"r_bar must be a finite distance >= 0, got {r_bar!r}")
    ins, outs = port_indices(cg_port, P, "cg_port")
    if ins.size != 3:
        raise ValueError(f"cg_port must have the 3 c.g. channels (x, y, phi), got {ins.size}")
    if psi is None:
        T = np.diag([1.0, 1.0, float(r_bar)])
    else:
        T = np.array([[1.0, 0.0, -r_bar * np.sin(psi)], [0.0, 1.0, r_bar * np.cos(psi)]])
    return add_mass(P, m2, cg_port, geometry=T, cond_limit=cond_limit)


# ---------------------------------------------------------------------------
# connection of structures (Section 4.4.3, Figs. 4.11-4.13, eq. 4.12)
# ---------------------------------------------------------------------------
def non_port_channels(ins: np.ndarray, outs: np.ndarray, m: int, p: int) -> tuple[np.ndarray, np.ndarray]:
    """The channels of a system that are not in its port (``f1``/``z1`` of Fig. 4.11).

    Parameters
    ----------
    ins, outs : array_like of int
        Port inputs and outputs (from :func:`port_indices`).
    m, p : int
        Numbers of inputs and outputs of the system.

    Returns
    -------
    rest_in, rest_out : ndarray of int
        The remaining inputs and outputs, in increasing order.
    """
    rest_in = np.setdiff1d(np.arange(m), ins)
    rest_out = np.setdiff1d(np.arange(p), outs)
    return rest_in, rest_out


def _singular_static_error(cond, where=""):
    return ValueError(
        f"the static term D22 + H11 of the attachment transfer functions is singular"
        f"{where} (condition number {cond:.3g}), so Q = (D22 + H11)^-1 of Fig. 4.13 "
        "does not exist. This happens with displacement- or velocity-output models, "
        "whose force-to-sensor transfer functions have no direct feedthrough; use "
        "acceleration-output models (force input, acceleration output) at the "
        "attachment"
    )


def _connection_operands(P, K, p_port, k_port, channel_order):
    """Validate the two structures and their ports for :func:`connect` / :func:`interface_system`.

    Returns ``(P, K, frd_mode, (pP, mP, pK, mK), (pin, pout, kin, kout))``.
    """
    if channel_order not in ("thesis", "original"):
        raise ValueError(f"channel_order must be 'thesis' or 'original', got {channel_order!r}")
    frd_mode = isinstance(P, np.ndarray) or isinstance(K, np.ndarray)
    if frd_mode:
        if not (isinstance(P, np.ndarray) and isinstance(K, np.ndarray)):
            raise TypeError("P and K must both be StateSpace or both FRD arrays (nf, ny, nu)")
        P = as_frd_array(P, name="P")
        K = as_frd_array(K, name="K", nf=P.shape[0])
        pP, mP = P.shape[1:]
        pK, mK = K.shape[1:]
    else:
        for nm, S in (("P", P), ("K", K)):
            if not isinstance(S, control.StateSpace):
                raise TypeError(f"{nm} must be a control.StateSpace or an FRD array, got {type(S).__name__}")
        pP, mP, pK, mK = P.noutputs, P.ninputs, K.noutputs, K.ninputs
    pin, pout = port_indices(p_port, P, "p_port")
    kin, kout = port_indices(k_port, K, "k_port")
    if pin.size != kin.size:
        raise ValueError(
            f"p_port has {pin.size} directions but k_port has {kin.size}: "
            "the attachment ports must match"
        )
    return P, K, frd_mode, (pP, mP, pK, mK), (pin, pout, kin, kout)


def connect(P: control.StateSpace | np.ndarray, K: control.StateSpace | np.ndarray, p_port: Port | tuple,
            k_port: Port | tuple, channel_order: str = "thesis", remove_dropped: bool = False,
            cond_limit: float = DEFAULT_COND_LIMIT, tol: float | None = None) -> control.StateSpace | np.ndarray:
    """Rigidly connect two structures at attachment ports (Figs. 4.11-4.13).

    Structure I is ``P`` with inputs ``(f1, f2)`` and outputs ``(z1, z2)``;
    structure II is ``K`` with inputs ``(f3, f4)``, outputs ``(z3, z4)``;
    ``f2/z2`` (``p_port``) and ``f3/z3`` (``k_port``) are the attachment
    channels.  With the systems diagonally augmented, ``z = T f``, the
    constraint ``R^* z = z2 - z3 = 0`` is enforced by constraint forces
    ``lambda``: ``z = T (f - R lambda)``, ``R = [0, I, -I, 0]^T`` (the
    structures push each other with equal and opposite forces).  Solving,

    ``lambda = B^-1 R^* T f``,  ``B = R^* T R = P22 + K11``,

    which is Fig. 4.12.  In state space (Fig. 4.13), with ``diag(P, K) =
    (A, B, C, D)``, ``Q = (R^* D R)^-1 = (D22 + H11)^-1`` and
    ``lambda = Q R^* (C x + D f)``::

        A_c = A - B R Q R^* C      B_c = B - B R Q R^* D
        C_c = C - D R Q R^* C      D_c = D - D R Q R^* D

    Written out this is Fig. 4.13, e.g. the ``x_P`` row is
    ``[A - B2 Q C2, +B2 Q G1 | B1 - B2 Q D21, +B2 Q H11, +B2 Q H11, +B2 Q H12]``.

    Differences from the printed figures (derived from the constraint
    equations above and verified against a direct M, D, K assembly in the
    tests):

    * Fig. 4.13 prints a minus sign on every entry that couples the two
      structures or carries ``f2``/``f3`` (``-B2 Q G1``, ``-B2 Q H11``,
      ``-F1 Q C2``, ``-H11 Q C2``, ``-D12 Q H11``, ``-H21 Q D21`` ...); with
      ``Q = (D22 + H11)^-1`` these entries are ``+`` (e.g. ``z2/f3 = D22 Q
      H11 > 0`` at high frequency for two masses, ``1/(m_1 + m_2)``).  The
      entries ``A - B2 Q C2``, ``E - F1 Q G1``, ``D11 - D12 Q D21``,
      ``F2 - F1 Q H12``, ``G2 - H21 Q G1``, ``H22 - H21 Q H12`` are right.
      Fig. 4.13's z2 row (``-H11 Q C2, -D22 Q G1, ...``) equals its z3 row,
      as it should, up to these signs.
    * Fig. 4.12: the z3 row starts ``K21 B^-1 P21, K21 B^-1 P22``; it must be
      ``K11 B^-1 P21, K11 B^-1 P22`` (z3 = z2).  The stray ``*`` in
      ``P12 B^-1 * K11`` is a typo.  Fig. 4.11: the (z2, f3), (z2, f4)
      entries print ``P12``; they are ``-P22 R1 B^-1 R2^* K11``,
      ``-P22 R1 B^-1 R2^* K12``.

    Parameters
    ----------
    P, K : control.StateSpace or ndarray (nf, ny, nu)
        The two structures (both state space or both FRD on one grid).
        Any number of attachment directions (MIMO ports).
    p_port, k_port : Port or (inputs, outputs)
        Attachment channels of ``P`` (f2, z2) and ``K`` (f3, z3); same
        number of directions, listed in corresponding order, sensors
        measuring the same quantity with the same gain.
    channel_order : {"thesis", "original"}
        ``"thesis"``: inputs ``(f1, f2, f3, f4)``, outputs ``(z1, z2, z3,
        z4)``, where ``f1``/``z1`` are ``P``'s non-port channels in
        increasing index order, ``f2``/``z2`` and ``f3``/``z3`` the port
        channels in port order, ``f4``/``z4`` ``K``'s non-port channels.
        ``"original"``: all of ``P``'s channels in ``P``'s order followed by
        all of ``K``'s in ``K``'s order.
    remove_dropped : bool
        Remove the ``2 n_dof`` dropped states with
        :func:`remove_dropped_modes` (state space only).
    cond_limit : float
        Condition-number limit for ``D22 + H11`` (``P22 + K11`` at every
        frequency for FRD).
    tol : float, optional
        Passed to :func:`remove_dropped_modes`.

    Returns
    -------
    control.StateSpace (state ``(x_P, x_K)`` unless modes are removed)
    or ndarray (nf, ny, nu).

    Raises
    ------
    ValueError
        Bad ports, or ``D22 + H11`` singular (displacement/velocity outputs).
    """
    (P, K, frd_mode, (pP, mP, pK, mK),
     (pin, pout, kin, kout)) = _connection_operands(P, K, p_port, k_port, channel_order)
    n = pin.size
    m_tot, p_tot = mP + mK, pP + pK
    # thesis ordering of the augmented channels; R on inputs (constraint
    # forces f - R lambda) and R^* on outputs, in the ORIGINAL concatenated
    # channel numbering
    in_order, out_order, Rin, Rs = _constraint_maps(pin, pout, kin, kout, mP, pP, mK, pK)

    if frd_mode:
        nf = P.shape[0]
        T = np.zeros((nf, p_tot, m_tot), complex)
        T[:, :pP, :mP] = P
        T[:, pP:, mP:] = K
        Bm = Rs[None] @ T @ Rin[None]
        c = relative_condition(Bm, norm2(P[:, pout][:, :, pin]) + norm2(K[:, kout][:, :, kin]))
        if np.any(c > cond_limit):
            k = int(np.argmax(c > cond_limit))
            raise ValueError(
                "P22 + K11 is singular at frequency index "
                f"{k} (condition number {c[k]:.3g}): the attachment transfer "
                "functions cannot be constrained there"
            )
        lam = np.linalg.solve(Bm, Rs[None] @ T)
        That = T - T @ Rin[None] @ lam
        if channel_order == "thesis":
            That = That[:, out_order][:, :, in_order]
        return That

    Ap, Bp, Cp, Dp = ss_matrices(P)
    Ak, Bk, Ck, Dk = ss_matrices(K)
    A = sla.block_diag(Ap, Ak)
    B = sla.block_diag(Bp, Bk).reshape(A.shape[0], m_tot)
    C = sla.block_diag(Cp, Ck).reshape(p_tot, A.shape[0])
    D = sla.block_diag(Dp, Dk).reshape(p_tot, m_tot)
    Qinv = Rs @ D @ Rin  # = D22 + H11
    c = relative_condition(Qinv, norm2(Dp[np.ix_(pout, pin)]) + norm2(Dk[np.ix_(kout, kin)]))
    if c > cond_limit:
        raise _singular_static_error(float(c))
    QRs = np.linalg.solve(Qinv, Rs)        # Q R^*
    Ac = A - B @ Rin @ QRs @ C
    Bc = B - B @ Rin @ QRs @ D
    Cc = C - D @ Rin @ QRs @ C
    Dc = D - D @ Rin @ QRs @ D
    if channel_order == "thesis":
        Bc, Dc = Bc[:, in_order], Dc[:, in_order]
        Cc, Dc = Cc[out_order], Dc[out_order]
    sysc = make_ss(Ac, Bc, Cc, Dc, P.dt)
    if remove_dropped:
        sysc = remove_dropped_modes(sysc, n, tol=tol)
    return sysc


def interface_system(P: control.StateSpace | np.ndarray, K: control.StateSpace | np.ndarray, p_port: Port | tuple,
                     k_port: Port | tuple, channel_order: str = "thesis") -> control.StateSpace | np.ndarray:
    """Two structures with an open interface loop, for flexible or uncertain joints.

    Returns ``G`` such that joining the ports through an interface element
    with force law ``u = Z e`` is the lower LFT ``F_l(G, Z)``:

    * upper channels: all inputs ``f`` and outputs ``z`` of ``P`` and ``K``
      (ordered as in :func:`connect`),
    * lower output ``e = z2 - z3``: the relative sensed motion of the
      attachment points (``n`` directions),
    * lower input ``u``: the interface force, applied as ``-u`` on ``P``'s
      port and ``+u`` on ``K``'s (``f - R u`` with the ``R`` of
      :func:`connect`).

    ``G = [[T, -T R], [R^* T, -R^* T R]]`` and
    ``F_l(G, Z) = T - T R Z (I + R^* T R Z)^-1 R^* T``.  ``Z = 0`` leaves the
    structures apart; ``Z = k`` on displacement outputs is a spring of
    stiffness ``k`` between the points; as ``Z -> infinity`` the result
    tends to the rigid connection :func:`connect`
    (``T - T R (R^* T R)^-1 R^* T``, Fig. 4.12).  A docking model with
    uncertain joint stiffness (Chapter 7) is ``F_l(G, Z)`` with ``Z``
    itself an LFT in the uncertainty.

    Parameters
    ----------
    P, K, p_port, k_port, channel_order
        As for :func:`connect`.

    Returns
    -------
    control.StateSpace or ndarray (nf, ny, nu)
        State ``(x_P, x_K)``; ``n`` extra outputs and inputs at the end.
    """
    (P, K, frd_mode, (pP, mP, pK, mK),
     (pin, pout, kin, kout)) = _connection_operands(P, K, p_port, k_port, channel_order)
    in_order, out_order, Rin, Rs = _constraint_maps(pin, pout, kin, kout, mP, pP, mK, pK)
    if channel_order == "original":
        in_order, out_order = np.arange(mP + mK), np.arange(pP + pK)
    if frd_mode:
        nf = P.shape[0]
        T = np.zeros((nf, pP + pK, mP + mK), complex)
        T[:, :pP, :mP] = P
        T[:, pP:, mP:] = K
        TR = T @ Rin[None]
        RT = Rs[None] @ T
        top = np.concatenate([T[:, out_order][:, :, in_order], -TR[:, out_order]], axis=2)
        bot = np.concatenate([RT[:, :, in_order], -(Rs[None] @ TR)], axis=2)
        return np.concatenate([top, bot], axis=1)
    Ap, Bp, Cp, Dp = ss_matrices(P)
    Ak, Bk, Ck, Dk = ss_matrices(K)
    A = sla.block_diag(Ap, Ak)
    ns = A.shape[0]
    B = sla.block_diag(Bp, Bk).reshape(ns, mP + mK)
    C = sla.block_diag(Cp, Ck).reshape(pP + pK, ns)
    D = sla.block_diag(Dp, Dk).reshape(pP + pK, mP + mK)
    Bg = np.hstack([B[:, in_order], -B @ Rin])
    Cg = np.vstack([C[out_order], Rs @ C])
    Dg = np.block([[D[np.ix_(out_order, in_order)], -D[out_order] @ Rin],
                   [Rs @ D[:, in_order], -Rs @ D @ Rin]])
    return make_ss(A, Bg, Cg, Dg, P.dt)


def _constraint_maps(pin, pout, kin, kout, mP, pP, mK, pK):
    """Thesis channel orders and the constraint matrices R (inputs), R^* (outputs)."""
    n = pin.size
    r1_in, r1_out = non_port_channels(pin, pout, mP, pP)
    r4_in, r4_out = non_port_channels(kin, kout, mK, pK)
    in_order = np.r_[r1_in, pin, mP + kin, mP + r4_in].astype(int)
    out_order = np.r_[r1_out, pout, pP + kout, pP + r4_out].astype(int)
    Rin = np.zeros((mP + mK, n))
    Rin[pin, np.arange(n)] = 1.0
    Rin[mP + kin, np.arange(n)] = -1.0
    Rs = np.zeros((n, pP + pK))
    Rs[np.arange(n), pout] = 1.0
    Rs[np.arange(n), pP + kout] = -1.0
    return in_order, out_order, Rin, Rs


def connect_lft(P: control.StateSpace | np.ndarray, K: control.StateSpace | np.ndarray, p_port: Port | tuple,
                cond_limit: float = DEFAULT_COND_LIMIT) -> control.StateSpace | np.ndarray:
    """Attachment LFT of eq. (4.12): ``F_l(P, -K^-1) = P11 - P12 (K + P22)^-1 P21``.

    ``K`` is the square force-to-sensor transfer matrix of structure II at
    its attachment point only (``K11`` of :func:`connect`), ``P``'s port
    channels play the role of ``P22``.  ``K`` is never inverted: with the
    constraint force ``lambda = (K + P22)^-1 P21 f1``, the state-space
    realisation (state ``(x_P, x_K)``, ``Q = (D22 + H)^-1``) is::

        A = [[A_P - B2 Q C2,  B2 Q C_K], [F Q C2,  A_K - F Q C_K]]
        B = [[B1 - B2 Q D21], [F Q D21]]
        C = [C1 - D12 Q C2,  D12 Q C_K]      D = D11 - D12 Q D21

    (``K = (A_K, F, C_K, H)``).  On FRD arrays it is computed frequency by
    frequency with ``np.linalg.solve``.

    Parameters
    ----------
    P : control.StateSpace or ndarray (nf, ny, nu)
    K : control.StateSpace or ndarray (nf, n, n)
        Attachment transfer matrix of the second structure (n x n).
    p_port : Port or (inputs, outputs)
        Attachment channels of ``P`` (n directions).

    Returns
    -------
    Same representation as ``P``: inputs ``f1`` and outputs ``z1`` (``P``'s
    non-port channels in increasing index order).  Equals the ``(z1, f1)``
    block of :func:`connect`.
    """
    frd_mode = isinstance(P, np.ndarray)
    pin, pout = port_indices(p_port, P, "p_port")
    n = pin.size
    if frd_mode:
        P = as_frd_array(P, name="P")
        K = as_frd_array(K, name="K", nf=P.shape[0], shape=(n, n))
        r_in, r_out = non_port_channels(pin, pout, P.shape[2], P.shape[1])
        P11 = P[:, r_out][:, :, r_in]
        P12 = P[:, r_out][:, :, pin]
        P21 = P[:, pout][:, :, r_in]
        P22 = P[:, pout][:, :, pin]
        S = K + P22
        c = relative_condition(S, norm2(K) + norm2(P22))
        if np.any(c > cond_limit):
            k = int(np.argmax(c > cond_limit))
            raise ValueError(f"K + P22 is singular at frequency index {k} (condition number {c[k]:.3g})")
        return P11 - P12 @ np.linalg.solve(S, P21)
    if not isinstance(K, control.StateSpace):
        raise TypeError("K must be a control.StateSpace when P is one")
    if K.ninputs != n or K.noutputs != n:
        raise ValueError(
            f"K must be the {n}x{n} attachment transfer matrix of structure II, got "
            f"{K.noutputs}x{K.ninputs}"
        )
    A, B, C, D = ss_matrices(P)
    E, F, G, H = ss_matrices(K)
    r_in, r_out = non_port_channels(pin, pout, P.ninputs, P.noutputs)
    B1, B2 = B[:, r_in], B[:, pin]
    C1, C2 = C[r_out], C[pout]
    D11, D12 = D[np.ix_(r_out, r_in)], D[np.ix_(r_out, pin)]
    D21, D22 = D[np.ix_(pout, r_in)], D[np.ix_(pout, pin)]
    Qinv = D22 + H
    c = relative_condition(Qinv, norm2(D22) + norm2(H))
    if c > cond_limit:
        raise _singular_static_error(float(c))
    QC2 = np.linalg.solve(Qinv, C2)
    QG = np.linalg.solve(Qinv, G)
    QD21 = np.linalg.solve(Qinv, D21)
    Acl = np.block([[A - B2 @ QC2, B2 @ QG], [F @ QC2, E - F @ QG]])
    Bcl = np.vstack([B1 - B2 @ QD21, F @ QD21])
    Ccl = np.hstack([C1 - D12 @ QC2, D12 @ QG])
    Dcl = D11 - D12 @ QD21
    return make_ss(Acl, Bcl, Ccl, Dcl, P.dt)


def remove_dropped_modes(sys: control.StateSpace, n_dof: int, tol: float | None = None,
                         method: str = "minreal") -> control.StateSpace:
    """Remove the ``2 n_dof`` states that drop out of a connection (Section 4.4.3).

    In the realisation of :func:`connect` (Fig. 4.13) the constraint forces
    make the *relative acceleration* of the joined points identically zero,
    ``R^* C_c = 0``.  The relative motion of the attachment points
    therefore obeys ``e'' = 0`` for every input: per connected degree of
    freedom a double eigenvalue at ``s = 0`` appears (a Jordan block), which
    is **uncontrollable** (no input moves the joint apart) but in general
    observable (an initial offset of the joint acts like a pre-load).  The
    transfer functions do not contain it.  These states are removed here by
    a controllability staircase (SLICOT ``TB01PD`` through
    :func:`control.minreal`, which keeps the controllable-and-observable
    part) with a tolerance; the number of removed states is checked.

    Why: with ``A x = 0``-type vectors ``v = A^-1 B R`` one finds
    ``A_c v = B R (I - Q R^* C A^-1 B R) = B R Q R^* G(0) R``, which is zero
    when the port transfer functions vanish at ``s = 0`` (acceleration
    outputs of a structure without rigid-body modes: ``G(s) = O(s^2)``).
    The generalised eigenvector follows from ``A^-2 B R``.  The quasi-static
    configuration held apart by the constraint force produces no
    acceleration anywhere, hence the modes are also unobservable: both
    ``ctrb`` and ``obsv`` lose ``2 n_dof`` rank (checked in the tests).

    If the port models carry a *constant* residual (the ``b^(r) c^(r)``
    term of eq. 5.1, nonzero at ``s = 0``), the dropped pair moves to the
    zeros of ``det(P22(s) + K11(s))`` near the origin -- a spurious, lightly
    damped, controllable and observable low-frequency mode -- and no exact
    removal exists.  ``method="nearest_zero"`` then truncates the
    ``2 n_dof`` eigenvalues of smallest modulus (ordered real Schur form
    decoupled by a Sylvester equation), which changes the transfer
    functions by that mode's contribution: a model-reduction step as the
    thesis suggests ("various model reduction methods").

    Parameters
    ----------
    sys : control.StateSpace
        Connected system from :func:`connect`.
    n_dof : int
        Number of connected degrees of freedom (directions of the port).
    tol : float, optional
        Rank tolerance for the staircase form (default: SLICOT's default,
        then ``1e-12``, ``1e-10``, ``1e-8`` times ``||[A B]||`` until exactly
        ``2 n_dof`` states are removed).
    method : {"minreal", "nearest_zero"}
        Exact minimal realisation (default) or modal truncation of the
        ``2 n_dof`` eigenvalues nearest ``s = 0``.

    Returns
    -------
    control.StateSpace
        Realisation with ``sys.nstates - 2 n_dof`` states and the same
        transfer functions.

    Raises
    ------
    ValueError
        If a minimal realisation does not remove exactly ``2 n_dof`` states
        (e.g. the input was not a connection, or other modes are
        uncontrollable/unobservable) -- the message gives the counts.
    """
    if not isinstance(sys, control.StateSpace):
        raise TypeError("remove_dropped_modes needs a control.StateSpace")
    n_dof = int(n_dof)
    if n_dof < 0:
        raise ValueError(f"n_dof must be >= 0, got {n_dof}")
    want = sys.nstates - 2 * n_dof
    if want < 0:
        raise ValueError(f"cannot remove {2 * n_dof} states from a {sys.nstates}-state system")
    if method not in ("minreal", "nearest_zero"):
        raise ValueError(f"method must be 'minreal' or 'nearest_zero', got {method!r}")
    if n_dof == 0:
        return sys
    A, B, C, D = ss_matrices(sys)
    if method == "nearest_zero":
        return _truncate_nearest_zero(A, B, C, D, 2 * n_dof, sys.dt)
    scale = max(1.0, np.linalg.norm(np.hstack([A, B]), 1), np.linalg.norm(np.vstack([A, C]), 1))
    tols = [tol] if tol is not None else [None, 1e-12 * scale, 1e-10 * scale, 1e-8 * scale]
    got = []
    for t in tols:
        r = control.minreal(sys, tol=t, verbose=False)
        got.append(r.nstates)
        if r.nstates == want:
            return r
    raise ValueError(
        f"expected {2 * n_dof} dropped states ({n_dof} connected degrees of freedom), but a "
        f"minimal realisation of the {sys.nstates}-state system has "
        f"{', '.join(map(str, got))} states for tolerance(s) {tols}; "
        "other modes are uncontrollable/unobservable or the tolerance is wrong"
    )


def _truncate_nearest_zero(A, B, C, D, n_drop, dt):
    """Drop the n_drop eigenvalues of A of smallest modulus (Schur + Sylvester)."""
    lam = np.linalg.eigvals(A)
    mods = np.sort(np.abs(lam))
    if n_drop >= mods.size:
        raise ValueError(f"cannot drop {n_drop} of {mods.size} states")
    lo, hi = mods[n_drop - 1], mods[n_drop]
    if not hi > lo * (1 + 1e-8) + 1e-300:
        raise ValueError(
            f"the {n_drop} eigenvalues nearest s = 0 are not separated from the rest "
            f"(|lambda| = {lo:.6g} vs {hi:.6g}): cannot tell which modes dropped out"
        )
    thr = np.sqrt(lo * hi) if lo > 0 else 0.5 * hi

    def keep(x, y=0.0):
        return abs(complex(x, y)) > thr

    T, Z, sdim = sla.schur(A, output="real", sort=keep)
    if sdim != A.shape[0] - n_drop:
        raise ValueError(
            f"ordered Schur form kept {sdim} states, expected {A.shape[0] - n_drop} "
            "(a complex pair straddles the threshold)"
        )
    k = sdim
    T11, T12, T22 = T[:k, :k], T[:k, k:], T[k:, k:]
    X = sla.solve_sylvester(T11, -T22, -T12)
    Bt, Ct = Z.T @ B, C @ Z
    return make_ss(T11, Bt[:k] - X @ Bt[k:], Ct[:, :k], D, dt)


def join_mdk(M1: npt.ArrayLike, D1: npt.ArrayLike, K1: npt.ArrayLike, M2: npt.ArrayLike, D2: npt.ArrayLike,
             K2: npt.ArrayLike, dofs1: Sequence[int],
             dofs2: Sequence[int]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Direct assembly of two M, D, K structures joined rigidly at some DOFs.

    The reference ("exact theoretical", Table 5.4) against which
    :func:`connect` is checked.  Degrees of freedom ``dofs1[k]`` of
    structure I and ``dofs2[k]`` of structure II become one.

    Returns
    -------
    M, D, K : ndarray
        Joined matrices; DOF ordering: all of structure I's DOFs in order,
        then structure II's non-joined DOFs in order.
    L2 : ndarray, shape (n2, n)
        Map from joined DOFs to structure II's DOFs (``q2 = L2 q``), e.g. to
        place structure II's forces.
    """
    mats1 = [as_finite_matrix(np.asarray(X, dtype=float), nm) for X, nm in ((M1, "M1"), (D1, "D1"), (K1, "K1"))]
    mats2 = [as_finite_matrix(np.asarray(X, dtype=float), nm) for X, nm in ((M2, "M2"), (D2, "D2"), (K2, "K2"))]
    n1, n2 = mats1[0].shape[0], mats2[0].shape[0]
    d1 = channel_indices(dofs1, n1, "dofs1", "degrees of freedom")
    d2 = channel_indices(dofs2, n2, "dofs2", "degrees of freedom")
    if d1.size != d2.size:
        raise ValueError("dofs1 and dofs2 must have the same length")
    rest2 = np.setdiff1d(np.arange(n2), d2)
    n = n1 + rest2.size
    L1 = np.zeros((n1, n))
    L1[:, :n1] = np.eye(n1)
    L2 = np.zeros((n2, n))
    L2[d2, d1] = 1.0
    L2[rest2, n1 + np.arange(rest2.size)] = 1.0
    out = [L1.T @ X1 @ L1 + L2.T @ X2 @ L2 for X1, X2 in zip(mats1, mats2)]
    return out[0], out[1], out[2], L2


def similar_realisations(sys: control.StateSpace, seed: int = 0) -> dict[str, control.StateSpace]:
    """Other internal realisations of the same input/output model (Section 5.4).

    The thesis checks that the LFT operations do not depend on the internal
    realisation ``[S^-1 A S, S^-1 B, C S, D]`` of an identified model, using
    diagonal and block-modal forms.  python-control holds *real*
    realisations (a complex diagonal ``A`` would be cast to real, silently
    dropping its imaginary part), so the diagonal form is represented by its
    real equivalent, the block-modal form.

    Parameters
    ----------
    sys : control.StateSpace
    seed : int
        Seed of the random similarity transform.

    Returns
    -------
    dict
        ``{"original", "block-modal", "balanced", "random S"}`` to StateSpace:
        the block-modal form (:func:`control.canonical_form`), a balanced
        realisation (:func:`control.balred` at full order) and a random,
        well-conditioned similarity transform.
    """
    if not isinstance(sys, control.StateSpace):
        raise TypeError(f"similar_realisations needs a StateSpace, got {type(sys).__name__}")
    if sys.nstates == 0:
        raise ValueError("a static system has no internal realisation to transform")
    n = sys.nstates
    block_modal, _ = control.canonical_form(sys, "modal")
    balanced = control.balred(sys, n, method="truncate")
    rng = np.random.default_rng(seed)
    S = rng.normal(size=(n, n)) + 3 * np.sqrt(n) * np.eye(n)
    A = np.linalg.solve(S, sys.A @ S)
    B = np.linalg.solve(S, sys.B)
    similar = control.ss(A, B, sys.C @ S, sys.D)
    return {"original": sys, "block-modal": block_modal, "balanced": balanced, "random S": similar}
