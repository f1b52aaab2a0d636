"""Block structure of the uncertainty ``Delta = diag(Delta_k)`` (thesis Section 6.3.2, Figure 6.1).

The structured singular value of eq. 6.4 is defined relative to a set of
block-diagonal perturbations.  :class:`BlockStructure` describes that set --
complex full blocks (possibly non-square), complex repeated scalars
``delta I_n`` and real repeated scalars (the docking block of Section 7.3) --
and knows which rows and columns of ``M`` each block owns.  It is shared by
the upper bound (:mod:`cfs_support.mu_upper`), the lower bound
(:mod:`cfs_support.mu_lower`) and the public API (:mod:`cfs_support.mu`).

Conventions: ``M`` maps the outputs ``w`` of ``Delta`` to its inputs ``z``
(``z = M w``, ``w = Delta z``); block ``k`` of size ``p_k x q_k`` owns ``q_k``
rows and ``p_k`` columns of ``M``.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from .validation import as_frd_array

__all__ = [
    "BlockStructure",
    "as_structure",
    "as_mu_matrix",
    "block_diag_scales",
    "frequency_chunks",
    "power_of_two_scale",
    "SCALE_FREE_BITS",
    "scale_free_data",
]

_KINDS = {"full": "full", "complex": "full", "scalar": "scalar", "repeated": "scalar",
          "real": "real"}


# --------------------------------------------------------------------------
# block structure
# --------------------------------------------------------------------------
class BlockStructure:
    """Block-diagonal uncertainty structure ``Delta = diag(Delta_k)``.

    Parameters
    ----------
    blocks : sequence
        One entry per block, in the order of the channels of ``M``:

        * ``n`` (int): ``n x n`` complex full block;
        * ``(p, q)`` or ``(p, q, "full")``: complex full block
          ``Delta_k`` of size ``p x q`` (non-square allowed);
        * ``(n, n, "scalar")``: complex repeated scalar ``delta I_n``;
        * ``(n, n, "real")``: real repeated scalar ``delta I_n``,
          ``delta in [-1, 1]`` (e.g. the docking block of Section 7.3).

    Notes
    -----
    ``M`` maps ``w`` (outputs of ``Delta``) to ``z`` (inputs of ``Delta``):
    block ``k`` owns ``q_k`` rows and ``p_k`` columns of ``M``, so ``M`` is
    ``sum(q) x sum(p)``.
    """

    def __init__(self, blocks: Sequence | BlockStructure) -> None:
        if isinstance(blocks, BlockStructure):
            blocks = blocks.blocks
        try:
            blocks = list(blocks)
        except TypeError as exc:
            raise TypeError("blocks must be a sequence of block descriptions") from exc
        if not blocks:
            raise ValueError("block structure is empty: at least one block is needed")
        parsed = []
        for i, b in enumerate(blocks):
            if isinstance(b, (bool, np.bool_)):
                raise TypeError(f"block {i}: {b!r} is a bool, not a block size; use an int n, (p, q) "
                                f"or (p, q, kind)")
            if isinstance(b, (int, np.integer)):
                p, q, kind = int(b), int(b), "full"
            else:
                if isinstance(b, (str, bytes)) or not isinstance(b, (Sequence, np.ndarray)):
                    raise TypeError(f"block {i}: expected an int n, (p, q) or (p, q, kind), got "
                                    f"{type(b).__name__} {b!r}")
                b = tuple(b)
                if len(b) == 2:
                    (p, q), kind = b, "full"
                elif len(b) == 3:
                    p, q, kind = b
                else:
                    raise ValueError(f"block {i}: expected n, (p, q) or (p, q, kind), got {b!r}")
                if not isinstance(kind, str) or kind.lower() not in _KINDS:
                    raise ValueError(f"block {i}: unknown kind {kind!r}; use 'full', 'scalar' or 'real'")
                kind = _KINDS[kind.lower()]
                if not all(isinstance(x, (int, np.integer)) and not isinstance(x, (bool, np.bool_))
                           for x in (p, q)):
                    raise ValueError(f"block {i}: sizes must be integers, got {b!r}")
                p, q = int(p), int(q)
            if p < 1 or q < 1:
                raise ValueError(f"block {i}: sizes must be positive, got {p} x {q}")
            if kind != "full" and p != q:
                raise ValueError(f"block {i}: a repeated scalar block ({kind}) must be square, got {p} x {q}")
            parsed.append((p, q, kind))
        self.blocks = parsed
        self.p = np.array([b[0] for b in parsed])
        self.q = np.array([b[1] for b in parsed])
        self.kinds = [b[2] for b in parsed]
        self.n_rows = int(self.q.sum())   # rows of M (Delta inputs z)
        self.n_cols = int(self.p.sum())   # columns of M (Delta outputs w)
        qoff = np.concatenate([[0], np.cumsum(self.q)])
        poff = np.concatenate([[0], np.cumsum(self.p)])
        self.rows = [slice(int(qoff[k]), int(qoff[k + 1])) for k in range(len(parsed))]
        self.cols = [slice(int(poff[k]), int(poff[k + 1])) for k in range(len(parsed))]
        # block index of every row / column
        self.row_block = np.repeat(np.arange(len(parsed)), self.q)
        self.col_block = np.repeat(np.arange(len(parsed)), self.p)

    @classmethod
    def from_ab13md(cls, nblock: ArrayLike, itype: ArrayLike) -> BlockStructure:
        """Structure from SLICOT AB13MD's ``nblock`` (sizes) and ``itype`` (1 real, 2 complex).

        Parameters
        ----------
        nblock : array_like of int
            Block sizes.
        itype : array_like of int
            1 for a real repeated scalar, 2 for a complex full block.

        Returns
        -------
        BlockStructure
        """
        nblock = np.atleast_1d(nblock)
        itype = np.atleast_1d(itype)
        if nblock.shape != itype.shape:
            raise ValueError(f"nblock has {nblock.size} entries but itype has {itype.size}")
        out = []
        for n, t in zip(nblock, itype):
            if t == 2:
                out.append((int(n), int(n), "full"))
            elif t == 1:
                out.append((int(n), int(n), "real"))
            else:
                raise ValueError(f"itype entries must be 1 (real) or 2 (complex), got {t}")
        return cls(out)

    def to_ab13md(self) -> tuple[np.ndarray, np.ndarray]:
        """``(nblock, itype)`` for SLICOT AB13MD (square full blocks, 1x1 real blocks only).

        Raises
        ------
        ValueError
            A block AB13MD cannot describe (non-square full, repeated complex
            scalar, real block larger than 1x1).
        """
        nblock, itype = [], []
        for p, q, kind in self.blocks:
            if kind == "full" and p == q:
                nblock.append(p)
                itype.append(2)
            elif kind == "real" and p == 1:
                nblock.append(1)
                itype.append(1)
            else:
                raise ValueError(
                    f"AB13MD handles only square full blocks and 1x1 real blocks, not {p} x {q} {kind}")
        return np.array(nblock), np.array(itype)

    @property
    def has_real(self) -> bool:
        """True if any block is a real repeated scalar."""
        return "real" in self.kinds

    def __len__(self) -> int:
        return len(self.blocks)

    def __repr__(self) -> str:
        return f"BlockStructure({self.blocks!r})"

    def check_matrix_shape(self, shape: tuple[int, ...], name: str = "M") -> None:
        """Raise ValueError unless ``shape[-2:]`` is ``(sum q, sum p)``.

        Parameters
        ----------
        shape : tuple of int
            Shape of ``M`` (``(nz, nw)`` or ``(nf, nz, nw)``).
        name : str
            Name used in the error message.
        """
        r, c = shape[-2:]
        if (r, c) != (self.n_rows, self.n_cols):
            sizes = ", ".join(f"{p}x{q}" for p, q, _ in self.blocks)
            msg = (f"{name} is {r} x {c} but the block sizes ({sizes}) imply "
                   f"{self.n_rows} x {self.n_cols} (rows = sum of block columns q = {self.n_rows}, "
                   f"columns = sum of block rows p = {self.n_cols})")
            if self.n_rows == self.n_cols and r != c:
                msg += f"; the blocks imply a square M but {name} is not square"
            raise ValueError(msg)


def as_structure(structure: BlockStructure | Sequence) -> BlockStructure:
    """Return ``structure`` as a :class:`BlockStructure` (passed through if it is one)."""
    if isinstance(structure, BlockStructure):
        return structure
    return BlockStructure(structure)


def as_mu_matrix(M: ArrayLike, structure: BlockStructure, name: str = "M") -> np.ndarray:
    """Validate ``M`` against ``structure`` and return it as a complex ``(nf, nz, nw)`` array.

    Parameters
    ----------
    M : array_like, shape (nz, nw) or (nf, nz, nw)
        One matrix or frequency-response data (``M`` of Figure 6.1).
    structure : BlockStructure
    name : str
        Name used in error messages.

    Returns
    -------
    ndarray, shape (nf, nz, nw)

    Raises
    ------
    TypeError
        Non-numeric data.
    ValueError
        Wrong number of dimensions, no frequencies, NaN/inf entries, or a
        shape that does not match the block sizes.
    """
    A = np.asarray(M)
    if not (np.issubdtype(A.dtype, np.number) or A.dtype == bool):
        raise TypeError(f"{name} must be a numeric (complex) array, got dtype {A.dtype}")
    if A.ndim == 2:
        A = A[None]
    elif A.ndim != 3:
        raise ValueError(f"{name} must be a matrix (n, m) or FRD array (nf, n, m), got shape {A.shape}")
    if A.ndim == 3 and A.shape[0] == 0:
        raise ValueError(f"{name} has no frequencies")
    A = as_frd_array(A, name=name)
    structure.check_matrix_shape(A.shape, name)
    return A




def block_diag_scales(d_scales: Sequence, s: BlockStructure, left: bool) -> np.ndarray:
    """Block-diagonal ``D_L`` (``left``, on the rows of M) or ``D_R`` from per-block scales.

    Parameters
    ----------
    d_scales : sequence
        Per block: ``(nf,)`` positive scale (full block) or ``(nf, n, n)``
        matrix (repeated-scalar block), as in :class:`cfs_support.mu.MuResult`.
    s : BlockStructure
    left : bool
        ``D_L`` of size ``sum q`` (True) or ``D_R`` of size ``sum p`` (False).

    Returns
    -------
    ndarray, shape (nf, n, n)
    """
    nf = np.shape(d_scales[0])[0]
    n = s.n_rows if left else s.n_cols
    D = np.zeros((nf, n, n), complex)
    for k, d in enumerate(d_scales):
        sl = s.rows[k] if left else s.cols[k]
        if s.kinds[k] == "full":
            size = sl.stop - sl.start
            D[:, sl, sl] = np.asarray(d)[:, None, None] * np.eye(size)
        else:
            D[:, sl, sl] = d
    return D


def frequency_chunks(nf: int, chunk: int) -> list[slice]:
    """Slices of at most ``chunk`` consecutive frequencies covering ``range(nf)``."""
    return [slice(i, min(i + chunk, nf)) for i in range(0, nf, chunk)]


def power_of_two_scale(M: np.ndarray) -> np.ndarray:
    """Per-frequency power of two nearest ``||M_f||_F`` (1 where ``M_f = 0``).

    Dividing by a power of two is exact in floating point, so the bounds of
    ``c M`` are ``c`` times those of ``M`` to the last bit when ``c`` is a
    power of two, and to rounding otherwise.
    """
    nrm = np.linalg.norm(M.reshape(M.shape[0], -1), axis=1)
    e = np.where(nrm > 0, np.round(np.log2(np.where(nrm > 0, nrm, 1.0))), 0.0)
    return np.exp2(e)


#: Mantissa bits kept by :func:`scale_free_data` (quantum 2**-30 ~ 9.3e-10 relative).
SCALE_FREE_BITS = 30


def scale_free_data(M: np.ndarray, bits: int = SCALE_FREE_BITS) -> tuple[np.ndarray, np.ndarray]:
    """The same optimisation data for ``M`` and ``c M`` (any ``c > 0``), up to rare rounding ties.

    Every frequency's ``M_f`` is divided by its largest entry modulus and the
    real and imaginary parts of every entry are rounded to ``bits`` mantissa
    bits.  For ``c M`` the quotient differs from that of ``M`` by a few
    roundings (relative ``~4 u``, ``u = 2**-53``), far below the quantum
    ``2**-bits``, so both round to the same matrix unless a part lies within
    ``~4 u`` of a rounding boundary (probability ``~8 u 2**bits ~ 4e-6`` per
    part for ``bits = 30``).  An optimiser run on the returned data therefore
    follows the same path for ``M`` and ``c M`` to the last bit, whatever its
    stopping accuracy; its result (a certificate) is then evaluated on the
    exact data.  The rounding is relative per entry (zeros stay zero), so the
    perturbation of ``D M D^-1`` is at most ``2**-bits`` elementwise
    relative (per real and imaginary part) for any diagonal ``D``.

    Parameters
    ----------
    M : ndarray, shape (nf, nz, nw)
        Complex data.
    bits : int
        Mantissa bits kept (1..52).

    Returns
    -------
    Mq : ndarray, shape (nf, nz, nw)
        Normalised, rounded data (largest entry modulus ~1).
    s : ndarray, shape (nf,)
        The divisor per frequency (``Mq ~ M / s``; 1 where ``M_f = 0``).
    """
    if not (isinstance(bits, (int, np.integer)) and 1 <= bits <= 52):
        raise ValueError(f"bits must be an integer in 1..52, got {bits!r}")
    M = np.asarray(M, complex)
    s = np.abs(M).reshape(M.shape[0], -1).max(axis=1) if M.size else np.ones(M.shape[0])
    s = np.where(s > 0, s, 1.0)
    X = M / s[:, None, None]

    def rnd(x):
        m, e = np.frexp(x)
        return np.ldexp(np.round(np.ldexp(m, bits)), e - bits)

    return rnd(X.real) + 1j * rnd(X.imag), s
