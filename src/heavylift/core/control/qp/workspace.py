"""The QP controller's arrays packed in one buffer, so the compiled tick takes few arguments.

A numba call checks the type of, and unboxes, every array argument on each call (≈ 0.1–0.2 µs
each on this machine): the assembly of :mod:`heavylift.core.control.qp.kernel` took 39 arrays a tick.
Everything the QP controller owns (its constants, the previous tick's values, the task rows'
diagnostics, the QP's H, f, A and bounds, q̈) lives here instead as views into one float64
buffer :attr:`QpWorkspace.data`, located by one int64 table :attr:`QpWorkspace.index`; the
compiled functions (:func:`heavylift.core.control.qp.kernel.fill_qp_packed`,
:func:`~heavylift.core.control.qp.kernel.qp_torques_packed`) take the two and rebuild the same views.
Nothing is computed here: the arithmetic and its order are :func:`~heavylift.core.control.qp.kernel.fill_qp`'s.

Layout of :attr:`QpWorkspace.index` (int64):

* ``[0:7]``: the kernel's ``rows`` flags (:mod:`heavylift.core.control.qp.kernel`), which the controller
  updates in place (:attr:`QpWorkspace.rows` is that view);
* ``[7:10]``: n (joints), the task rows, k (ZMP rows);
* ``[10:]``: the start of each slot of :data:`SLOTS` in :attr:`QpWorkspace.data`, in that
  order, then the buffer's length.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

#: Number of the kernel's ``par`` entries (:mod:`heavylift.core.control.qp.kernel`).
PAR_SIZE = 15
#: Number of the kernel's ``rows`` flags.
ROW_FLAGS = 7
#: Where the slot starts begin in the index table.
SLOT_START = ROW_FLAGS + 3

#: The slots, in buffer order (the order the compiled functions unpack them in); shapes in
#: terms of n (joints), r (task rows) and k (ZMP rows).
SLOTS: tuple[str, ...] = (
    "par", "gains", "limits", "stiffness", "post_w", "nnr", "joint_range",  # constants
    "jac_prev", "com_prev", "v_prev",  # the previous tick's
    "err", "rate", "bias", "acc", "post", "force", "moment", "spring", "offset", "M",  # the tick's rows
    "H", "f", "A", "lower", "upper", "qddot",  # the QP and its solution
    "tau_w",  # a constant, appended last so the slots before it keep their numbers
)


def slot_shapes(n: int, r: int, k: int) -> dict[str, tuple[int, ...]]:
    """Each slot's shape for n joints, r task rows and k ZMP rows."""
    return {
        "par": (PAR_SIZE,), "gains": (3, r), "limits": (2, n), "stiffness": (6,), "post_w": (n,),
        "nnr": (3, k), "joint_range": (n, 2), "jac_prev": (r, n), "com_prev": (3,), "v_prev": (2, 3),
        "err": (r,), "rate": (r,), "bias": (r,), "acc": (r,), "post": (n,), "force": (2, 3),
        "moment": (2, 3), "spring": (n,), "offset": (n,), "M": (n, n), "H": (n, n), "f": (n,),
        "A": (n + k, n), "lower": (2 * n + k,), "upper": (2 * n + k,), "qddot": (n,),
        "tau_w": (n,),
    }


class QpWorkspace:
    """One zeroed float64 buffer holding every slot of :data:`SLOTS`, and its index table.

    Args:
        n: joints (QP variables).
        rows: task rows (the stacked Jacobian's rows).
        k: ZMP constraint rows.

    Each slot is an attribute: a C-contiguous view into :attr:`data` (``ws.H`` is n×n, ...);
    writing into it writes the buffer the compiled tick reads. Rebinding an attribute to
    another array would cut it off from the buffer, so write into the views (``ws.par[2] = x``,
    ``ws.gains[:] = ...``).
    """

    par: NDArray[np.float64]
    gains: NDArray[np.float64]
    limits: NDArray[np.float64]
    stiffness: NDArray[np.float64]
    post_w: NDArray[np.float64]
    nnr: NDArray[np.float64]
    joint_range: NDArray[np.float64]
    jac_prev: NDArray[np.float64]
    com_prev: NDArray[np.float64]
    v_prev: NDArray[np.float64]
    err: NDArray[np.float64]
    rate: NDArray[np.float64]
    bias: NDArray[np.float64]
    acc: NDArray[np.float64]
    post: NDArray[np.float64]
    force: NDArray[np.float64]
    moment: NDArray[np.float64]
    spring: NDArray[np.float64]
    offset: NDArray[np.float64]
    M: NDArray[np.float64]
    H: NDArray[np.float64]
    f: NDArray[np.float64]
    A: NDArray[np.float64]
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    qddot: NDArray[np.float64]
    tau_w: NDArray[np.float64]

    def __init__(self, n: int, rows: int, k: int) -> None:
        shapes = slot_shapes(n, rows, k)
        sizes = [int(np.prod(shapes[name])) for name in SLOTS]
        starts = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        #: The buffer [mixed units, per slot].
        self.data = np.zeros(int(starts[-1]))
        #: The index table (module docstring).
        self.index = np.zeros(SLOT_START + len(SLOTS) + 1, dtype=np.int64)
        self.index[ROW_FLAGS:SLOT_START] = (n, rows, k)
        self.index[SLOT_START:] = starts
        #: The kernel's ``rows`` flags, a view into :attr:`index`.
        self.rows: NDArray[np.int64] = self.index[:ROW_FLAGS]
        self.n, self.task_rows, self.k = n, rows, k
        for name, start, size in zip(SLOTS, starts, sizes):
            setattr(self, name, self.data[start:start + size].reshape(shapes[name]))

    def view(self, name: str) -> NDArray[np.float64]:
        """The slot ``name`` (a view into :attr:`data`)."""
        if name not in SLOTS:
            raise KeyError(f"no QP workspace slot {name!r} (slots: {', '.join(SLOTS)})")
        array: NDArray[np.float64] = getattr(self, name)
        return array
