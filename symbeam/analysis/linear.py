"""Linearisation of a hub-beam model: ``x' = A x + B u``, ``y = C x + D u`` about rest, steady
spin or any state of a trajectory.

The derived equations ``R(q, q', q'', tau) = M(q) q'' - f(q, q', tau) = 0`` are differentiated by
AD at the state ``(q0, q0')`` with its own accelerations ``q0'' = M^-1 f`` (zero at rest and at
steady spin; the slope of the trajectory elsewhere)::

    M dq'' + R_q' dq' + R_q dq + R_tau dtau = 0

so that, with the states ``x = (dq, dq')`` and the hub torque as input when the hub is free,

.. math::
    A = \\begin{bmatrix} 0 & I \\\\ -M^{-1} R_q & -M^{-1} R_{q'} \\end{bmatrix}, \\qquad
    B = \\begin{bmatrix} 0 \\\\ -M^{-1} R_\\tau \\end{bmatrix}

(``R_tau = -e_0``: the torque acts on the hub angle). With the hub prescribed (``hub="prescribed"``:
the hub turns at its given rate, a servo holds it) the states are the deformation coordinates
and their rates alone and there is no input. The outputs are the hub angle and rate (free hub),
the tip deflection ``u_y(L)`` and the root bending strain (the curvature ``kappa(0)``, 1/m; a
fibre at distance ``c`` from the centre line strains by ``c kappa``), both to first order in
the deformation.

The eigenvalues of ``A`` are ``lambda = -zeta omega +- i omega sqrt(1 - zeta^2)`` for each
vibration mode (``zeta = 0`` for the undamped beam), and zero for the free hub's rigid rotation.
"""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np

from ..errors import bad_value
from ..model.hub_beam import HubBeamModel
from .modal import steady_state

ABOUT = ("rest", "spin", "state")
HUBS = ("free", "prescribed")
#: Damping ratios below this are the eigensolver's round-off (an undamped model's are exactly 0).
ROUNDOFF = 1e-9


@dataclasses.dataclass(frozen=True)
class LinearSystem:
    """``x' = A x + B u``, ``y = C x + D u`` with named states, inputs and outputs.

    Attributes
    ----------
    A, B, C, D : ndarray
        The state-space matrices (``B`` and ``D`` have no columns when the hub is prescribed).
    states, inputs, outputs : tuple of str
        Names: ``theta, <coordinates>, dtheta, d<coordinates>`` (free hub), ``tau``; ``theta``,
        ``omega``, ``tip_uy``, ``root_bending_strain`` (of the first beam, of several; a 3-D model's
        ``tip_uz`` after them, and ``tip_phi`` with the section's frame).
    about : str
        The state linearised about, in words.
    x0 : ndarray
        That state ``(q0, q0')`` (all coordinates, the hub's included).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    about: str
    x0: np.ndarray

    @property
    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of ``A``, ordered by their modulus."""
        lam = np.linalg.eigvals(self.A)
        return lam[np.argsort(np.abs(lam), kind="stable")]

    def modes(self, tol: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
        """Natural frequencies ``omega = |lambda|`` (rad/s) and damping ratios
        ``zeta = -Re(lambda) / |lambda|`` of the vibration modes, one per conjugate pair (the
        rigid rotation of a free hub, ``|lambda| <= tol * max|lambda|``, left out), lowest first."""
        lam = self.eigenvalues
        top = np.abs(lam).max(initial=0.0)
        keep = (np.abs(lam) > tol * top) & (lam.imag > 0)
        lam = lam[keep]
        zeta = -lam.real / np.abs(lam)
        return np.abs(lam), np.where(np.abs(zeta) < ROUNDOFF, 0.0, zeta)

    def to_dict(self) -> dict:
        """The JSON layout: ``A``, ``B``, ``C``, ``D`` (lists of rows), ``states``, ``inputs``,
        ``outputs``, ``eigenvalues`` (``[real, imag]`` pairs), ``about``."""
        rows = lambda M: np.asarray(M, dtype=float).tolist()
        return {"A": rows(self.A), "B": rows(self.B), "C": rows(self.C), "D": rows(self.D),
                "states": list(self.states), "inputs": list(self.inputs), "outputs": list(self.outputs),
                "eigenvalues": [[float(v.real), float(v.imag)] for v in self.eigenvalues],
                "about": self.about}

    def to_control(self):
        """A ``control.StateSpace`` of python-control (``pip install symbeam[control]``), with the
        names of the states, inputs and outputs."""
        try:
            import control
        except ImportError:
            raise ImportError("LinearSystem.to_control needs python-control: pip install control "
                              "(or symbeam[control])") from None
        return control.ss(self.A, self.B, self.C, self.D, states=list(self.states),
                          inputs=list(self.inputs), outputs=list(self.outputs))

    def describe(self) -> str:
        omega, zeta = self.modes()
        shown = ", ".join(f"{w / (2 * np.pi):.4g} Hz" + (f" (zeta {z:.3g})" if z > 1e-9 else "")
                          for w, z in zip(omega[:4], zeta[:4]))
        return (f"linear system about {self.about}: {len(self.states)} states, inputs "
                f"({', '.join(self.inputs) or 'none'}), outputs ({', '.join(self.outputs)}); "
                f"lowest modes {shown}")


def linearize(model: HubBeamModel, about: str = "rest", *, Omega: float | None = None, q=None, qd=None,
              tau: float = 0.0, hub: str = "free") -> LinearSystem:
    """The linearisation of ``model`` about rest, a steady spin or a given state.

    Parameters
    ----------
    model : HubBeamModel
    about : {"rest", "spin", "state"}
        ``rest``: undeformed, at rest; ``spin``: the relative equilibrium at the hub rate
        ``Omega`` (the centrifugal stretch from :func:`symbeam.analysis.modal.steady_state`); ``state``:
        the coordinates ``q`` and rates ``qd`` given (e.g. ``res.q[i]``, ``res.qd[i]`` of a
        simulation) with the torque ``tau`` acting then.
    hub : {"free", "prescribed"}
        ``free``: the hub angle is a state and the torque the input (the default, a slew's
        plant); ``prescribed``: the hub follows its given motion (the deformation alone; no input).

    Returns
    -------
    LinearSystem

    Examples
    --------
    The free-hub beam at rest: the rigid rotation (two zero eigenvalues) and the vibration modes.

    >>> from symbeam import HubBeamModel
    >>> lin = linearize(HubBeamModel.build("fem", 4))
    >>> lin.inputs, lin.outputs
    (('tau',), ('theta', 'omega', 'tip_uy', 'root_bending_strain'))
    >>> f"{lin.modes()[0][0] / (2 * 3.141592653589793):.3f} Hz"
    '1.755 Hz'
    """
    if not isinstance(model, HubBeamModel):
        raise bad_value("model", model, "a symbeam HubBeamModel")
    if about not in ABOUT:
        raise bad_value("about", about, f"one of {ABOUT}")
    if hub not in HUBS:
        raise bad_value("hub", hub, f"one of {HUBS}")
    n = model.n
    if about == "rest":
        q0, qd0, where = np.zeros(n), np.zeros(n), "rest"
    elif about == "spin":
        if Omega is None:
            raise bad_value("Omega", Omega, "the spin rate (rad/s) when about='spin'")
        st = steady_state(model, Omega)
        q0, qd0, where = st.q, st.qd, f"steady spin at {st.Omega:g} rad/s"
    else:
        q0, qd0 = (_state(v, name, model) for v, name in ((q, "q"), (qd, "qd")))
        where = f"the state at hub angle {q0[0]:.6g} rad, rate {qd0[0]:.6g} rad/s"
    if not np.isfinite(tau):
        raise bad_value("tau", tau, "a finite torque (N m)")
    if about == "spin" and hub == "free" and tau != 0.0:
        raise bad_value("tau", tau, "0 at a steady spin (the free hub then turns at a constant rate)")
    jac = _jacobians(model)
    M, R = (np.array(v) for v in jac(q0, qd0, np.zeros(n), tau)[2:5:2])
    qdd0 = np.linalg.solve(M, -R.ravel())            # the state's own accelerations (R is linear in them)
    K, G, M, Bu = (np.array(v) for v in jac(q0, qd0, qdd0, tau)[:4])
    keep = np.arange(n) if hub == "free" else np.arange(1, n)
    Mi = np.linalg.solve(M[np.ix_(keep, keep)], np.eye(keep.size))
    m = keep.size
    A = np.block([[np.zeros((m, m)), np.eye(m)],
                  [-Mi @ K[np.ix_(keep, keep)], -Mi @ G[np.ix_(keep, keep)]]])
    B = np.vstack([np.zeros((m, 1)), -Mi @ Bu[keep]]) if hub == "free" else np.zeros((2 * m, 0))
    tip = np.array(_tip_row(model)(q0)).ravel()[keep]
    strain = np.zeros(n)                        # the (first) beam's root curvature, from its transverse coordinates
    strain[1 + model.field_blocks[0][1]] = model.basis.curvature(np.array([0.0]))[0]
    strain = strain[keep]
    rows = [tip, strain]
    names = ("tip_uy", "root_bending_strain")
    for channel in (("tip_uz",) if model.dims == 3 else ()) + (("tip_phi",) if model.sectioned else ()):
        rows.append(np.array(_tip_row(model, channel)(q0)).ravel()[keep])     # the flapwise tip, its twist
        names += (channel,)
    C = np.vstack([np.c_[np.array(r)[None, :], np.zeros((1, m))] for r in rows])
    if hub == "free":
        hub_rows = np.zeros((2, 2 * m))
        hub_rows[0, 0] = hub_rows[1, m] = 1.0
        C, names = np.vstack([hub_rows, C]), ("theta", "omega") + names
    labels = model.eom.labels
    states = tuple(labels[i] for i in keep) + tuple("d" + labels[i] for i in keep)
    return LinearSystem(A=A, B=B, C=C, D=np.zeros((C.shape[0], B.shape[1])), states=states,
                        inputs=("tau",) if hub == "free" else (), outputs=names, about=where,
                        x0=np.r_[q0, qd0])


def _state(v, name: str, model: HubBeamModel) -> np.ndarray:
    if v is None:
        raise bad_value(name, v, f"{model.n} numbers when about='state'")
    a = np.asarray(v, dtype=float).ravel()
    if a.shape != (model.n,) or not np.all(np.isfinite(a)):
        raise bad_value(name, v, f"{model.n} finite numbers, ordered as {model.eom.labels}")
    return a


def _jacobians(model: HubBeamModel) -> ca.Function:
    """``(q, qd, qdd, tau) -> R_q, R_qd, M, R_tau, R`` (kept with the model); ``R`` at ``qdd = 0``
    is ``-f``, which gives the state's own accelerations."""
    key = "linear_jacobians"
    if key not in model.cache:
        eom = model.eom
        q, qd, qdd, u = eom.q, eom.qd, ca.SX.sym("qdd", eom.n), ca.SX.sym("tau")
        res = eom.residual(q, qd, qdd, u)
        model.cache[key] = ca.Function(
            "linear_jacobians", [q, qd, qdd, u],
            [ca.jacobian(res, q), ca.jacobian(res, qd), ca.jacobian(res, qdd), ca.jacobian(res, u), res],
            ["q", "qd", "qdd", "tau"], ["R_q", "R_qd", "M", "R_tau", "R"])
    return model.cache[key]


def _tip_row(model: HubBeamModel, channel: str = "tip_uy") -> ca.Function:
    e = model.energies
    tip = e.tip_uy if channel == "tip_uy" else e.tips[0][{"tip_uz": 3, "tip_phi": 5}[channel]]
    return ca.Function("tip_row", [e.q], [ca.jacobian(tip, e.q)], ["q"], [f"d_{channel}_dq"])
