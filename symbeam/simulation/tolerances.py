"""The integrators' tolerances and options: ``atol`` in metres of beam displacement, made a
tolerance of every state and algebraic variable (:func:`absolute_tolerances`), and the options of
``casadi.integrator`` for a run (:func:`integrator_options`)."""

from __future__ import annotations

import math

import numpy as np

from ..assembly.dae import SystemDAE
from ..model.hub_beam import HubBeamModel

#: Default tolerances of :func:`symbeam.simulate` (``atol`` in metres of beam displacement).
DEFAULT_RTOL, DEFAULT_ATOL = 1e-6, 1e-8
#: Least absolute tolerance of IDAS's algebraic variables (see :func:`symbeam.simulate`).
ALGEBRAIC_ATOL = 1e-8
#: Factor on the roundoff of the accelerations for their least tolerance (:func:`~symbeam.model.hub_beam.acceleration_roundoff`).
ROUNDOFF_MARGIN = 1.0
#: Factor on ``atol`` for the rates of the axial coordinates (see :func:`symbeam.simulate`).
AXIAL_RATE_TOLERANCE = 100.0


def integrator_options(model: HubBeamModel, request, built, start) -> dict:
    """The options of ``casadi.integrator`` for a run of :func:`symbeam.simulate` (IDAS, CVODES), the
    user's last: ``request``, ``built``, ``start`` its phases' products
    (:mod:`symbeam.simulation.simulate`)."""
    sys_dae, atol, grid, z0 = built.sys_dae, request.atol, request.grid, start.z0
    # BDF orders 3-5 are not A-stable: the undamped axial and high bending modes (eigenvalues
    # near the imaginary axis, up to ~1e4 rad/s) make them collapse the step; BDF2 is A-stable.
    # The Newton matrix of IDAS, [[-cj I, 0, 0], [0, -cj I, I], [dr/dq, dr/dv, M]], is solved
    # by sparse LU (csparse): twice as fast as CasADi's default sparse QR on these blocks.
    opts = {"abstol": atol, "reltol": request.rtol, "max_num_steps": 20000, "max_order": 2,
            "linear_solver": "csparse",
            # SUNDIALS's own messages on stderr ("At t = ..., mxstep steps taken ...") repeat what
            # the SimulationError says, once per retried chunk
            "disable_internal_warnings": True}
    if built.solver == "idas":
        opts["suppress_algebraic"] = True
        opts["abstolv"] = list(absolute_tolerances(model, sys_dae, atol))
        if model.layout.gravity and z0 is not None:
            # gravity loads the structure at once at t = 0 (a sagged start: its hub): IDAS's own
            # first step is then too long at tight tolerances (the error test fails down to
            # 1e-11 s); a thousandth of the time the start's largest acceleration takes to move by atol
            accelerations = np.arange(sys_dae.n_z) if sys_dae.z_order is None else sys_dae.z_order
            a0 = float(np.abs(z0[accelerations < sys_dae.n_accelerations]).max(initial=0.0))
            if a0 > 0:
                opts["step0"] = min(1e-3 * math.sqrt(2 * atol / a0), 1e-3 * (grid[1] - grid[0]))
    else:
        opts["abstol"] = atol / sys_dae.x_scale.max()      # CVODES takes one: the strictest
    opts.update(request.options or {})
    return opts


def absolute_tolerances(model: HubBeamModel, sys_dae: SystemDAE, atol: float) -> np.ndarray:
    """The absolute tolerance of every state and algebraic variable of the implicit form.

    The algebraic variables (accelerations, running sums, their recurrences) are kept out of
    the error test; their tolerance enters only the Newton iterations' convergence test, where
    at tight tolerances the roundoff of the stiff axial forces in them exceeds atol and the
    corrector never converges (NS-PIM 41 at rtol 1e-10, atol 1e-12: 15331 convergence failures
    of IDAS, 37 s for 5 s of spin-up; with 1e-10 or more on them: none, 0.3 s, the same result).
    A floor, so that the default tolerances keep their accuracy. The roundoff grows with the
    mesh: NS-PIM 161 at rtol 1e-10 needs 1e-6 on the accelerations (options={"abstolv": [...]},
    as benchmarks/speed.py does for its references).
    """
    # atol is in metres (m/s) of beam displacement: a coordinate moving the beam by s metres
    # a unit (a Hermite slope, a normalised mode) gets atol / s (ShapeBasis.coordinate_scales)
    tol = atol / sys_dae.x_scale
    # the axial rates move at the axial frequencies (~1e4 rad/s): a rate error dv there
    # displaces the beam by about dv / omega_axial, so they get AXIAL_RATE_TOLERANCE x atol
    # (the exact model, whose u1 carries the foreshortening, excites them: 3235 instead of
    # 9880 steps for FEM 10 at 4 rad/s, the tip as accurate; other models: no change)
    first = model.n if sys_dae.kind == "prescribed" else model.n + 1
    tol[first - 1 + model.axial_coordinates] *= AXIAL_RATE_TOLERANCE
    ztol = np.full(sys_dae.n_z, max(atol, ALGEBRAIC_ATOL))
    accelerations = np.arange(sys_dae.n_z) if sys_dae.z_order is None else sys_dae.z_order
    # the exact model forms its strains from positions (|r'| - 1, of order L): their roundoff
    # is acceleration_roundoff; the linear strains of the others round off with the displacements
    floor = ROUNDOFF_MARGIN * model.acceleration_roundoff
    ztol[accelerations < sys_dae.n_accelerations] = max(atol, ALGEBRAIC_ATOL, floor)
    return np.r_[tol, ztol]
