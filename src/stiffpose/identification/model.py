"""The linear observation model ``B x = c`` in the joint compliances x = 1/k.

Measurement i (pose q_i, wrench w_i, deflection c_i) gives
``A_i = J_i · diag(J_iᵀ w_i)`` (6 × n, eq. 7-12) so that ``c_i = A_i x``.
"""

from __future__ import annotations

import numpy as np


def observation_matrix(robot, q, wrench, rows: int = 6) -> np.ndarray:
    """Stacked ``A_i``: ``q (m, n)``, ``wrench (m, 6)`` → ``(m, rows, n)``; ``rows`` 6 or 3 (translations).

    Examples
    --------
    >>> import stiffpose as sp
    >>> r = sp.load_robot("fanuc_m10ia")
    >>> A = observation_matrix(r, np.zeros((2, 6)), [[0, 0, -60, 0, 0, 0]] * 2)
    >>> A.shape
    (2, 6, 6)
    >>> x = 1 / r.stiffness
    >>> bool(np.allclose(A[0] @ x, sp.deflection(r, np.zeros(6), [0, 0, -60, 0, 0, 0])))
    True
    """
    J = robot.jacobian(np.asarray(q, float))
    tau = np.einsum("...ai,...a->...i", J, np.asarray(wrench, float))
    return (J * tau[..., None, :])[..., :rows, :]
