"""Small flexible plants shared by the control test modules (not a test module).

Built from M, D, K with :mod:`cfs_support.assembly` (never from the truth
simulators): a grounded chain of ``n`` masses, Rayleigh damping, force inputs
at every mass and displacement or acceleration outputs; and the two chains of
the docking tests (structure I grounded, structure II free-free with a
rigid-body mode) with their direct M, D, K join as the independent reference.
"""
import control
import numpy as np

from cfs_support.assembly import chain_mdk, join_mdk, mdk_statespace

W = np.logspace(-1, 1.5, 150)

# structure I: grounded chain; structure II: free-free chain (rigid-body mode)
M1, D1, K1 = chain_mdk([1.0, 2.0, 1.5], [0.02, 0.03, 0.01], [1.0, 3.0, 2.0])
M2, D2, K2 = chain_mdk([0.5, 0.3], [0.0, 0.01], [0.0, 2.0])
ACC = ("acceleration",)


def rel(a, b):
    """Largest entry error relative to the largest entry of the reference ``b``."""
    return np.max(np.abs(a - b)) / np.max(np.abs(b))


def docking_plants(port1=(2,), port2=(0,)):
    """P (force at every mass -> acceleration), K11 at port2, docked reference."""
    P = mdk_statespace(M1, D1, K1, outputs=ACC)
    E2 = np.eye(2)[:, list(port2)]
    K = mdk_statespace(M2, D2, K2, force_map=E2, sensor_map=E2.T, outputs=ACC)
    Mj, Dj, Kj, L2 = join_mdk(M1, D1, K1, M2, D2, K2, list(port1), list(port2))
    rest = [i for i in range(3) if i not in port1]
    S = np.eye(Mj.shape[0])[:, rest]
    Pd = mdk_statespace(Mj, Dj, Kj, force_map=S, sensor_map=S.T, outputs=ACC)
    return P, K, Pd, rest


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
