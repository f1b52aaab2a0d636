"""Small flexible plants shared by the control test modules (not a test module).

Built from M, D, K with :mod:`cfs_support.assembly` (never from the truth
simulators): a grounded chain of ``n`` masses, Rayleigh damping, force inputs
at every mass and displacement or acceleration outputs.
"""
import control
import numpy as np

from cfs_support.assembly import chain_mdk, mdk_statespace


def flex_plant(n=3, accel=False):
    """Chain of n masses (1.0, 1.2, 0.8), springs (40, 30, 20), D = 0.002 K + 0.01 M."""
    M, _, K = chain_mdk([1.0, 1.2, 0.8][:n], [0.0] * n, [40.0, 30.0, 20.0][:n])
    D = 0.002 * K + 0.01 * M
    return mdk_statespace(M, D, K, outputs=("acceleration",) if accel else ("displacement",))


def small_problem():
    """Normalised 2-state problem: D11=0, D12'[C1 D12]=[0 I], D21[B1' D21']=[0 I], D22=0."""
    A = np.array([[0.0, 1.0], [-4.0, -0.4]])
    B1 = np.array([[0.0, 0.0], [1.0, 0.0]])
    B2 = np.array([[0.0], [1.0]])
    C1 = np.array([[1.0, 0.0], [0.0, 0.0]])
    D12 = np.array([[0.0], [1.0]])
    C2 = np.array([[1.0, 0.0]])
    D21 = np.array([[0.0, 1.0]])
    B = np.hstack([B1, B2])
    C = np.vstack([C1, C2])
    D = np.block([[np.zeros((2, 2)), D12], [D21, np.zeros((1, 1))]])
    return control.StateSpace(A, B, C, D), (A, B1, B2, C1, C2, D12, D21)
