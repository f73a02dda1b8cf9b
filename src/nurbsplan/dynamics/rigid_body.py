"""Rigid-body dynamics of a :class:`~nurbsplan.dynamics.model.DynamicsModel` through Pinocchio.

Joint-space equation of motion (Featherstone, *Rigid Body Dynamics Algorithms*, 2008):

``M(q) qdd + N(q, qd) + tau_f(qd) = tau``,  ``N(q, qd) = C(q, qd) qd + g(q)``

- ``M(q)``: composite rigid-body algorithm (CRBA, Featherstone ch. 6), symmetrised (Pinocchio
  fills the upper triangle only);
- ``N(q, qd)``: recursive Newton-Euler (RNEA, ch. 5) with zero acceleration;
- forward dynamics: articulated-body algorithm (ABA, ch. 7) with ``tau - tau_f(qd)``.

Pinocchio has no batched API, so the functions over sample arrays loop in Python over the
samples; the per-call cost is a few microseconds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.linalg import eigh

from nurbsplan.dynamics.model import N_JOINTS, DynamicsModel, build_pinocchio_model
from nurbsplan.errors import InvalidInputError


@dataclass(frozen=True, eq=False)
class Dynamics:
    """A built model: the description, its ``pinocchio.Model`` and a scratch ``pinocchio.Data``.

    The ``data`` member is the explicit workspace Pinocchio's algorithms write into; a
    ``Dynamics`` must not be shared between threads. Build it with :func:`dynamics`.
    """

    spec: DynamicsModel
    model: pin.Model
    data: pin.Data

    def friction(self, qd: np.ndarray) -> np.ndarray:
        """Friction torque (N m) of the model at ``qd`` (rad/s), shape (..., 6); zeros if none."""
        if self.spec.friction is None:
            return np.zeros_like(qd)
        return self.spec.friction.torque(qd)


def dynamics(spec: DynamicsModel | None = None) -> Dynamics:
    """Build the Pinocchio model and workspace for ``spec`` (default: the nominal KR 16-2)."""
    spec = DynamicsModel() if spec is None else spec
    if not isinstance(spec, DynamicsModel):
        raise InvalidInputError(f"spec must be a DynamicsModel; got {type(spec)}")
    model = build_pinocchio_model(spec)
    return Dynamics(spec, model, model.createData())


def _samples(name: str, values: object) -> tuple[np.ndarray, bool]:
    array = np.asarray(values, dtype=float)
    single = array.ndim == 1
    array = np.atleast_2d(array)
    if array.ndim != 2 or array.shape[1] != N_JOINTS:
        raise InvalidInputError(
            f"{name} has shape {np.asarray(values).shape}; "
            f"expected ({N_JOINTS},) or (n, {N_JOINTS})"
        )
    if not np.all(np.isfinite(array)):
        row = int(np.argwhere(~np.isfinite(array))[0, 0])
        raise InvalidInputError(f"{name}[{row}] is {array[row].tolist()}; expected finite values")
    return array, single


def _matching(names: tuple[str, ...], arrays: tuple[object, ...]) -> tuple[list[np.ndarray], bool]:
    out = []
    single = True
    for name, values in zip(names, arrays, strict=True):
        array, one = _samples(name, values)
        out.append(array)
        single = single and one
    n = {a.shape[0] for a in out}
    if len(n) != 1:
        raise InvalidInputError(
            f"{', '.join(names)} have {[a.shape[0] for a in out]} samples; expected equal counts"
        )
    return out, single


def mass_matrix(dyn: Dynamics, q: object) -> np.ndarray:
    """Joint-space inertia matrix ``M(q)`` (CRBA, symmetrised).

    Parameters
    ----------
    q : array_like, shape (6,) or (n, 6)
        Joint positions (rad).

    Returns
    -------
    ndarray, shape (6, 6) or (n, 6, 6)
        ``M`` (kg m^2), symmetric positive definite.
    """
    (qs,), single = _matching(("q",), (q,))
    out = np.empty((qs.shape[0], N_JOINTS, N_JOINTS))
    for k in range(qs.shape[0]):
        upper = np.triu(pin.crba(dyn.model, dyn.data, qs[k]))
        out[k] = upper + np.triu(upper, 1).T
    return out[0] if single else out


def nonlinear_effects(dyn: Dynamics, q: object, qd: object) -> np.ndarray:
    """``N(q, qd) = C(q, qd) qd + g(q)`` (RNEA with zero acceleration), without friction.

    Parameters
    ----------
    q, qd : array_like, shape (6,) or (n, 6)
        Joint positions (rad) and velocities (rad/s).

    Returns
    -------
    ndarray, shape (6,) or (n, 6)
        Torque (N m).
    """
    (qs, vs), single = _matching(("q", "qd"), (q, qd))
    zero = np.zeros(N_JOINTS)
    out = np.empty_like(qs)
    for k in range(qs.shape[0]):
        out[k] = pin.rnea(dyn.model, dyn.data, qs[k], vs[k], zero)
    return out[0] if single else out


def gravity_torque(dyn: Dynamics, q: object) -> np.ndarray:
    """Gravity torque ``g(q)`` (N m), shape (6,) or (n, 6): RNEA at rest."""
    (qs,), single = _matching(("q",), (q,))
    out = np.empty_like(qs)
    for k in range(qs.shape[0]):
        out[k] = pin.computeGeneralizedGravity(dyn.model, dyn.data, qs[k])
    return out[0] if single else out


def inverse_dynamics(dyn: Dynamics, q: object, qd: object, qdd: object) -> np.ndarray:
    """Joint torque ``M qdd + N + tau_f(qd)`` (N m) needed for ``qdd``: RNEA plus friction.

    Parameters
    ----------
    q, qd, qdd : array_like, shape (6,) or (n, 6)
        Joint positions (rad), velocities (rad/s), accelerations (rad/s^2).

    Returns
    -------
    ndarray, shape (6,) or (n, 6)
    """
    (qs, vs, accs), single = _matching(("q", "qd", "qdd"), (q, qd, qdd))
    out = np.empty_like(qs)
    for k in range(qs.shape[0]):
        out[k] = pin.rnea(dyn.model, dyn.data, qs[k], vs[k], accs[k])
    out += dyn.friction(vs)
    return out[0] if single else out


def forward_dynamics(dyn: Dynamics, q: object, qd: object, tau: object) -> np.ndarray:
    """Joint acceleration (rad/s^2) under ``tau`` (ABA with ``tau - tau_f(qd)``).

    Parameters
    ----------
    q, qd, tau : array_like, shape (6,) or (n, 6)
        Joint positions (rad), velocities (rad/s), applied torques (N m).

    Returns
    -------
    ndarray, shape (6,) or (n, 6)
    """
    (qs, vs, taus), single = _matching(("q", "qd", "tau"), (q, qd, tau))
    net = taus - dyn.friction(vs)
    out = np.empty_like(qs)
    for k in range(qs.shape[0]):
        out[k] = pin.aba(dyn.model, dyn.data, qs[k], vs[k], net[k])
    return out[0] if single else out


def kinetic_energy(dyn: Dynamics, q: object, qd: object) -> np.ndarray:
    """Kinetic energy ``qd^T M(q) qd / 2`` (J), shape () or (n,)."""
    (qs, vs), single = _matching(("q", "qd"), (q, qd))
    m = mass_matrix(dyn, qs)
    out = 0.5 * np.einsum("ni,nij,nj->n", vs, m, vs)
    return out[0] if single else out


def potential_energy(dyn: Dynamics, q: object) -> np.ndarray:
    """Gravitational potential energy (J) relative to the base origin, shape () or (n,)."""
    (qs,), single = _matching(("q",), (q,))
    out = np.empty(qs.shape[0])
    for k in range(qs.shape[0]):
        out[k] = pin.computePotentialEnergy(dyn.model, dyn.data, qs[k])
    return out[0] if single else out


def inertia_ratios(controller: Dynamics, plant: Dynamics, q: object) -> np.ndarray:
    """Generalised eigenvalues ``alpha`` of ``M_c(q) v = alpha M_p(q) v``, ascending.

    ``alpha < 1`` along a direction where the controller underestimates the plant's inertia;
    Eq. 3 stays stable while every ``alpha`` exceeds
    :meth:`~nurbsplan.dynamics.controller.PidGains.stability_threshold`.

    Parameters
    ----------
    q : array_like, shape (6,) or (n, 6)
        Joint positions (rad).

    Returns
    -------
    ndarray, shape (6,) or (n, 6)
    """
    (qs,), single = _matching(("q",), (q,))
    m_c = mass_matrix(controller, qs)
    m_p = mass_matrix(plant, qs)
    out = np.array([eigh(a, b, eigvals_only=True) for a, b in zip(m_c, m_p, strict=True)])
    return out[0] if single else out
