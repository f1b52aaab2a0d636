"""Small flexible plants shared by the control test modules (not a test module).

Built from M, D, K with :mod:`cfs_support.assembly` (never from the truth
simulators): a grounded chain of ``n`` masses, Rayleigh damping, force inputs
at every mass and displacement or acceleration outputs.
"""
import numpy as np

from cfs_support.assembly import chain_mdk, mdk_statespace


def flex_plant(n=3, accel=False):
    """Chain of n masses (1.0, 1.2, 0.8), springs (40, 30, 20), D = 0.002 K + 0.01 M."""
    M, _, K = chain_mdk([1.0, 1.2, 0.8][:n], [0.0] * n, [40.0, 30.0, 20.0][:n])
    D = 0.002 * K + 0.01 * M
    return mdk_statespace(M, D, K, outputs=("acceleration",) if accel else ("displacement",))
