"""The condensed QP of the translational MPC, per drone and axis.

Each axis is predicted at the solve period h = 1 / rate by one of two models:

* the double integrator ``p+ = p + h v + h^2/2 u, v+ = v + h u`` (the kinematic twin:
  the commanded acceleration acts at once), state ``(p, v)``;
* the double integrator behind a first-order lag of time constant tau,
  ``da/dt = (u - a) / tau`` (the rigid body: the attitude loop has to tilt the drone
  before the acceleration arrives; tau is identified from the simulated drone by
  :func:`swarmdes.sim.controllers.inner_model.identify_inner_loop`), state
  ``(p, v, a)``, discretised exactly for a zero-order-held u (matrix exponential).

Either can carry a linear drag ``dv/dt = ... - k v`` (k in 1/s: the rotor drag of
:class:`~swarmdes.sim.crazyflie.Effects` linearised at hover, when the plant models it).

Over a horizon of N steps the plan u_0..u_{N-1} minimises

    sum_k q_p (p_k - p_ref)^2 + q_v (v_k - v_ref)^2 + r u_k^2  + terminal LQR cost

(the terminal weight solves the discrete algebraic Riccati equation). The problem is
condensed: with x = (e, v, v_ref[, a]), e = p - p_ref, the gradient is g = G x, the
unconstrained optimum u* = K x, and the velocity change after k steps is
``v_k - v_0 = (A u)_k + (D x)_k`` (D = 0 without the lag).

The linear algebra is NumPy's (LAPACK) alone: the matrix exponential by scaling and
squaring of its Taylor series (:func:`expm`), the Riccati equation from the stable
eigenvectors of its symplectic matrix (:func:`solve_dare`). SciPy's ``expm`` and
``solve_discrete_are`` give the same to round-off (tests/sim/test_qp_daqp.py) but
importing ``scipy.linalg`` costs about 0.25 s of CPU, more than four kinematic mission
runs (docs/simulation.md, "Where the time goes").
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

from ...foundation.extras import missing_extra
from ..crazyflie import ParameterError

try:
    import numpy as np
except ImportError as _exc:  # pragma: no cover - exercised by monkeypatched imports
    raise missing_extra("numpy", "sim") from _exc

if TYPE_CHECKING:
    from numpy.typing import NDArray


class _Weights(Protocol):
    """What the condensation reads of :class:`~swarmdes.sim.controllers.mpc.MPCConfig`."""

    @property
    def horizon(self) -> int: ...
    @property
    def rate(self) -> float: ...
    @property
    def q_position(self) -> float: ...
    @property
    def q_velocity(self) -> float: ...
    @property
    def r_acceleration(self) -> float: ...


__all__ = ["CondensedQP", "build_condensed_qp", "axis_model", "expm", "solve_dare"]


@dataclass(frozen=True)
class CondensedQP:
    """The per-instance condensed QP: min 1/2 u'Hu + g'u, lbx <= u <= ubx, lba <= A u <= uba.

    With e = p - p_ref: g = gx_e * e + gx_v * v - gr_v * v_ref (vectors of length N),
    plus a term in the lag state a when ``lag_time_constant`` > 0; A u gives the
    velocity change v_k - v_0 after k = 1..N steps, less ``velocity_offset @ x``.
    """

    horizon: int
    dt: float
    hessian: NDArray[np.float64]  # (N, N)
    hessian_inverse: NDArray[np.float64]  # (N, N)
    constraint: NDArray[np.float64]  # (N, N), lower triangular, A
    g_position_error: NDArray[np.float64]  # (N,)
    g_velocity: NDArray[np.float64]  # (N,)
    g_velocity_ref: NDArray[np.float64]  # (N,)
    terminal_weight: NDArray[np.float64]  # (nx, nx), DARE solution
    # With x = (e, v, v_ref[, a]): the gradient g = gradient_gain @ x, the unconstrained
    # optimum u* = -H^-1 g = gain @ x, and the velocity changes A u* + D x = velocity_gain @ x.
    gradient_gain: NDArray[np.float64]  # (N, 3) or (N, 4)
    gain: NDArray[np.float64]  # (N, 3) or (N, 4)
    velocity_gain: NDArray[np.float64]  # (N, 3) or (N, 4)
    velocity_offset: NDArray[np.float64]  # (N, 3) or (N, 4), D
    lag_time_constant: float = 0.0  # s; 0: the plain double integrator
    drag: float = 0.0  # 1/s, linear drag of the prediction model

    @property
    def lagged(self) -> bool:
        """True if x has the fourth row a (the realised acceleration behind the lag)."""
        return self.lag_time_constant > 0.0

    @property
    def plain(self) -> bool:
        """True for the undamped double integrator without lag (velocity_offset = 0)."""
        return self.lag_time_constant <= 0.0 and self.drag <= 0.0


def expm(m: NDArray[np.float64]) -> NDArray[np.float64]:
    """The matrix exponential of a small square ``m``: scaled by 2^-s to a 1-norm of at
    most 1/2, its Taylor series to 18 terms (remainder below 2^-19 / 19! ~ 1e-23 relative
    to the norm), squared s times (Higham, "Functions of Matrices", SIAM 2008, Sec. 10.3)."""
    norm = float(np.abs(m).sum(axis=0).max())
    s = max(0, math.ceil(math.log2(norm / 0.5))) if norm > 0.5 else 0
    a = m / float(2**s)
    term = np.eye(m.shape[0])
    out = term.copy()
    for k in range(1, 19):
        term = term @ a / k
        out = out + term
    for _ in range(s):
        out = out @ out
    return out


def solve_dare(
    a: NDArray[np.float64], b: NDArray[np.float64], q: NDArray[np.float64], r: NDArray[np.float64]
) -> NDArray[np.float64]:
    """The stabilising solution X of ``X = A'XA - A'XB (R + B'XB)^-1 B'XA + Q``.

    X = U2 U1^-1 for the eigenvectors (U1; U2) of the n eigenvalues inside the unit
    circle of the symplectic matrix [[A + G A^-T Q, -G A^-T], [-A^-T Q, A^-T]],
    G = B R^-1 B' (Pappas, Laub and Sandell, IEEE TAC 25(4), 1980), then one Newton step
    (Hewer, IEEE TAC 16(4), 1971: the Stein equation of the closed loop, solved through
    its Kronecker form) to take the eigenvectors' error of ~1e-13 to round-off. Needs A
    invertible: every model here is a matrix exponential. Raises ValueError if there is
    no stabilising solution (the eigenvalues do not split n inside, n outside, or the
    stable eigenvectors' U1 is singular).
    """
    n = a.shape[0]
    a_it = np.linalg.inv(a).T
    g = b @ np.linalg.solve(r, b.T)
    z = np.block([[a + g @ a_it @ q, -g @ a_it], [-a_it @ q, a_it]])
    w, v = np.linalg.eig(z)
    order = np.argsort(np.abs(w))
    if not np.abs(w[order[n - 1]]) < 1.0 < np.abs(w[order[n]]):
        raise ValueError(f"riccati equation: eigenvalues {w!r} do not split at the unit circle")
    u1, u2 = v[:n, order[:n]], v[n:, order[:n]]
    if not np.linalg.cond(u1) < 1e12:  # the stable subspace is not a graph: unstabilisable
        raise ValueError("riccati equation: no stabilising solution (U1 singular)")
    x = np.real(np.linalg.solve(u1.T, u2.T).T)  # U2 U1^-1; the pairs make it real
    k = np.linalg.solve(r + b.T @ x @ b, b.T @ x @ a)
    ac = a - b @ k
    rhs = q + k.T @ r @ k
    x = np.linalg.solve(np.eye(n * n) - np.kron(ac.T, ac.T), rhs.reshape(-1)).reshape(n, n)
    return np.asarray(0.5 * (x + x.T), dtype=np.float64)


def axis_model(
    h: float, lag: float, drag: float = 0.0
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Discrete (A, B) of one axis over h: the double integrator, behind a lag ``lag`` s
    (state (p, v, a)), with a linear ``drag`` in 1/s; exact for a zero-order-held input."""
    if lag <= 0.0 and drag <= 0.0:
        return np.array([[1.0, h], [0.0, 1.0]]), np.array([[0.5 * h * h], [h]])
    nx = 3 if lag > 0.0 else 2
    m = np.zeros((nx + 1, nx + 1))
    m[0, 1] = 1.0
    m[1, 1] = -drag
    if lag > 0.0:
        m[1, 2] = 1.0
        m[2, 2] = -1.0 / lag
        m[2, 3] = 1.0 / lag
    else:
        m[1, 2] = 1.0
    e = expm(m * h)
    return e[:nx, :nx].copy(), e[:nx, nx:].copy()


def build_condensed_qp(
    config: _Weights, lag_time_constant: float = 0.0, drag: float = 0.0
) -> CondensedQP:
    """Condense the MPC of ``config`` (behind a lag of ``lag_time_constant`` s, 0: none;
    with a linear ``drag`` in 1/s, 0: none)."""
    n = config.horizon
    h = 1.0 / config.rate
    lag = float(lag_time_constant)
    drag = float(drag)
    a, b = axis_model(h, lag, drag)
    nx = a.shape[0]
    q = np.zeros((nx, nx))
    q[0, 0], q[1, 1] = config.q_position, config.q_velocity
    r = np.array([[config.r_acceleration]])
    # With q_velocity = 0 (q, a) is still detectable through the position, so the DARE
    # has a stabilising solution (the lag state is seen through the velocity).
    try:
        p_term = solve_dare(a, b, q, r)
    except ValueError as err:  # LinAlgError too: a period so long the model overflows
        raise ParameterError(f"mpc rate={config.rate!r} Hz: {err}") from None
    # Stacked predictions X = Phi x0 + Gamma U, X = (x_1, ..., x_N).
    phi = np.zeros((nx * n, nx))
    gamma = np.zeros((nx * n, n))
    powers = [np.eye(nx)]
    for _ in range(n):
        powers.append(a @ powers[-1])
    for k in range(n):
        phi[nx * k : nx * k + nx] = powers[k + 1]
        for j in range(k + 1):
            gamma[nx * k : nx * k + nx, j] = (powers[k - j] @ b)[:, 0]
    qbar = np.kron(np.eye(n), q)
    qbar[-nx:, -nx:] = p_term
    hess = 2.0 * (gamma.T @ qbar @ gamma + config.r_acceleration * np.eye(n))
    hess = 0.5 * (hess + hess.T)
    gx = 2.0 * gamma.T @ qbar @ phi  # multiplies x0
    gr = 2.0 * gamma.T @ qbar @ np.tile(np.eye(nx), (n, 1))  # multiplies the reference
    # Position columns coincide (the position of x_k depends on p_0 with weight 1), so
    # the gradient depends on p_0 - p_ref only: the MPC is translation invariant.
    assert np.allclose(gx[:, 0], gr[:, 0])
    hess_inv = np.asarray(np.linalg.inv(hess), dtype=np.float64)
    phi_v = phi[1::nx]  # velocity rows of Phi: v_k = phi_v x0 + A u
    if lag <= 0.0 and drag <= 0.0:
        constraint = h * np.tril(np.ones((n, n)))
        gradient_gain = np.column_stack([gx[:, 0], gx[:, 1], -gr[:, 1]])
        offset = np.zeros((n, 3))
    elif lag <= 0.0:
        constraint = gamma[1::nx].copy()
        gradient_gain = np.column_stack([gx[:, 0], gx[:, 1], -gr[:, 1]])
        offset = np.column_stack([phi_v[:, 0], phi_v[:, 1] - 1.0, np.zeros(n)])
    else:
        constraint = gamma[1::nx].copy()  # velocity rows of Gamma
        gradient_gain = np.column_stack([gx[:, 0], gx[:, 1], -gr[:, 1], gx[:, 2]])
        offset = np.column_stack([phi_v[:, 0], phi_v[:, 1] - 1.0, np.zeros(n), phi_v[:, 2]])
    gain = -hess_inv @ gradient_gain
    return CondensedQP(
        horizon=n,
        dt=h,
        hessian=hess,
        hessian_inverse=hess_inv,
        constraint=constraint,
        g_position_error=gx[:, 0].copy(),
        g_velocity=gx[:, 1].copy(),
        g_velocity_ref=gr[:, 1].copy(),
        terminal_weight=p_term,
        gradient_gain=gradient_gain,
        gain=gain,
        velocity_gain=constraint @ gain + offset,
        velocity_offset=offset,
        lag_time_constant=lag,
        drag=drag,
    )
