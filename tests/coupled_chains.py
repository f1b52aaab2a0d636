"""Fast synthetic coupled structures shared by test_modal_weights and test_connection (thesis 5.3, 5.5-5.7).

Primary structure P: a grounded two-mass chain; secondary S: a free two-mass
structure attached at its mass 1 (like Str2 under the CFS).  Both have
stiffness-proportional damping with the same coefficient, so the joined
structure is classically damped and real-mode models (eq. 5.1) are exact.
"""
import warnings

import numpy as np
from scipy.linalg import eigh

from cfs_support import assembly as asm
from cfs_support import modal_weights as mw
from cfs_support.experiment import exact_frf
from cfs_support.modal import ModalModel

BETA = 0.01


W = np.geomspace(0.2, 6.0, 500)


MP, KP = np.diag([1.0, 2.0]), np.array([[4.0, -3.0], [-3.0, 3.0]])   # chain k = (1, 3)


MS = np.diag([0.5, 0.3])


KS = 2.0 * np.array([[1.0, -1.0], [-1.0, 1.0]])


def modal_exact(M, K, gauge=None, beta=BETA, inputs=None):
    """Exact real-mode inertance model (forces and accelerations at every DOF);
    rigid modes go to the residual; an arbitrary gauge c = s phi, b = phi / s."""
    lam, phi = eigh(K, M)
    flex = lam > 1e-9 * lam.max()
    R = phi[:, ~flex] @ phi[:, ~flex].T
    f = np.sqrt(lam[flex])
    s = np.ones(f.size) if gauge is None else np.asarray(gauge, float)
    c, b = phi[:, flex] * s, (phi[:, flex] / s).T
    inputs = list(range(M.shape[0])) if inputs is None else inputs
    return ModalModel(f=f, zeta=beta * f / 2, c=c, b=b[:, inputs], residual=R[:, inputs])


def mdk_sys(M, K, beta=BETA):
    return asm.mdk_statespace(M, beta * K, K, outputs=("acceleration",))


def with_mass(M, dof, m):
    M = M.copy()
    M[dof, dof] += m
    return M


def primary_structure():
    """P's identified base (gauge unknown to the procedure) and its weights from a
    0.5 mass at mass 2 (its own mass unit)."""
    base = modal_exact(MP, KP, gauge=[1.7, 0.4], inputs=[0])
    Hm = exact_frf(mdk_sys(with_mass(MP, 1, 0.5), KP), W)[:, :, :1]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        wt = mw.identify_attachment_weights(base, W, Hm, {"m2": np.array([[0.0, 1.0]])}, "m2", 1.0, mass_unit=0.5)
    return base, wt
