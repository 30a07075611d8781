"""Hub torque-profile optimisation: rest-to-rest slews of the hub-beam system.

The problem (a direct transcription of an optimal-control problem, solved by IPOPT)::

    find        tau(t) on N intervals (piecewise constant or continuous piecewise linear)
    subject to  M(q, qd) qdd = f(q, qd, tau) [+ D(t)]     (the optimiser's model, implicit form,
                                                            corrected by the given model)
                q(0) = 0, qd(0) = 0                        (at rest, undeformed)
                theta(T_f) = dtheta, theta'(T_f) = 0       (rest-to-rest slew)
                [deformation and its rates = 0 at T_f]     (default: all of them)
                [tau(0) = tau(T_f) = 0]                    (default, linear profile)
                |tau| <= tau_max, [|tau'| <= rate_max]
    minimising  effort     int_0^T_f tau^2 dt / (tau_ref^2 T_f)
                vibration  E_vib(T_f) / E_ref  (+ 1e-6 effort, which makes the optimum unique)
                mixed      effort + weight * E_vib(T_f) / E_ref
                time       T_f, with E_vib(T_f) <= max_vibration (a bisection on T_f)
                [+ smoothing * T_f int tau'^2 dt / tau_ref^2]   (default smoothing 0.01)

The residual vibration energy ``E_vib = V(q) + T(q, qd) - H^2 / (2 M_theta_theta(q))`` is the
strain energy plus the kinetic energy relative to the rigid rotation with the same angular
momentum ``H = dT/d theta'`` (the least kinetic energy any hub rate could leave): it is the
energy of the free vibration once the torque is removed. ``tau_ref = tau_max`` and
``E_ref = J dtheta^2 / T_f^2`` with ``J`` the rigid inertia about the hub axis. A robust problem
has several copies of the dynamics (model parameters off nominal) that share the torque, and
minimises their worst (or mean) vibration energy.

**Optimise on a reduced model corrected by the given one, verify on the given one.** The
optimiser works on a Rayleigh-Ritz reduction of the given model (:class:`Reduction`: 3 bending
modes of the beam on the free hub through :class:`~symbeam.bases.projected.ProjectedBasis`, the
first-order model of them for an exact model), collocated (Gauss-Legendre by default; ``degree``
points on ``substeps`` sub-intervals of each control interval) through ``casadi.nlpsol`` with
the residual of :func:`symbeam.model.lagrange.derive`, rebuilt as the polynomial it is
(:mod:`~symbeam.control.optimize.polynomial`). Pass after pass (:mod:`~symbeam.control.optimize.correction`),
the given model's simulated response to the last torque corrects the reduced equations by the
force ``D(t)`` they miss along it. :meth:`SlewSolution.verify` re-simulates the torque on the
given model on a fine grid (Radau IIA in C, IDAS on the virtual machine) and measures the
residual tip vibration after the manoeuvre; :func:`compare` does the same for the paper's sine
torque and the input-shaped commands (:mod:`~symbeam.control.optimize.shaping`) for the same slew.

The parts, one module each, imports flowing one way: :mod:`~symbeam.control.optimize.profile` (the
torque), :mod:`~symbeam.control.optimize.collocation` (the scheme), :mod:`~symbeam.control.optimize.reduction`
(the optimiser's model), :mod:`~symbeam.control.optimize.measures` (rigid inertia, sine torque,
vibration energy), :mod:`~symbeam.control.optimize.polynomial`, :mod:`~symbeam.control.optimize.transcription`
(the NLP), :mod:`~symbeam.control.optimize.guess`, :mod:`~symbeam.control.optimize.correction`,
:mod:`~symbeam.control.optimize.verify`, :mod:`~symbeam.control.optimize.solution`,
:mod:`~symbeam.control.optimize.solve` (IPOPT and the passes), :mod:`~symbeam.control.optimize.mintime`,
:mod:`~symbeam.control.optimize.slew` (the problem and its builder), :mod:`~symbeam.control.optimize.shaping`,
:mod:`~symbeam.control.optimize.report` (the comparison) and :mod:`~symbeam.control.optimize.robustness`.
Every public name is importable from ``symbeam.control.optimize``.

A thin builder in the manner of rockit, each step a new immutable problem::

    >>> from symbeam import HubBeamModel
    >>> from symbeam.control.optimize import Slew, Collocation, compare
    >>> model = HubBeamModel.build("nspim", 21)                      # doctest: +SKIP
    >>> sol = (Slew(model, dtheta=4.49, T_f=10.0)                    # doctest: +SKIP
    ...        .control("linear", intervals=50, tau_max=10.0)
    ...        .minimize("mixed")
    ...        .reduce(transverse_modes=3, axial_modes=0)
    ...        .method(Collocation(degree=5, substeps=2, points="legendre"))
    ...        .solve())
    >>> report = compare(sol)                                          # doctest: +SKIP
    >>> report.residual_amplitude, report.baseline_residual_amplitude  # doctest: +SKIP
    >>> robust = Slew(model, 4.49, 10.0).make_robust("E=0.9:1.1:5")   # doctest: +SKIP
"""

from __future__ import annotations

from .collocation import Collocation
from .correction import Corrector
from .measures import rigid_inertia, sine_tau0, vibration_energy
from .profile import PROFILES, TorqueProfile
from .reduction import Reduction
from .report import SlewReport, compare
from .robustness import RobustParameter
from .slew import OBJECTIVES, ROBUST_MEASURES, Slew, optimize_slew
from .solution import SlewSolution
from .solve import GUESSES, InfeasibleSlewError, OptimizationError
from .transcription import TIME_REGULARIZATION, VIBRATION_REGULARIZATION
from .verify import Verification, verify_torque

__all__ = ["PROFILES", "OBJECTIVES", "GUESSES", "ROBUST_MEASURES", "VIBRATION_REGULARIZATION",
           "TIME_REGULARIZATION", "InfeasibleSlewError", "OptimizationError", "TorqueProfile", "Collocation",
           "vibration_energy", "rigid_inertia", "sine_tau0", "Reduction", "Corrector", "RobustParameter",
           "Slew", "Verification", "verify_torque", "SlewSolution", "SlewReport", "compare", "optimize_slew"]
