"""The explicit form ``x' = F(t, x, p)`` solved from the implicit form assembled from cells.

The implicit form's algebraic equations are linear in the accelerations,
``alg(t, x, z) = G_z(x) z + alg(t, x, 0)`` with ``G_z = M(q) / s`` (the mass matrix, divided by
the model's stiffness scale, in the banded order of :func:`symbeam.assembly.dae.build_dae`). So

.. math::

    z^*(t, x) = -G_z^{-1}\\,\\mathrm{alg}(t, x, 0), \\qquad F(t, x) = \\mathrm{ode}(t, x, z^*),

one evaluation of the equations at ``z = 0``, one of their Jacobian (for ``G_z``), a sparse
``LDL^T`` factorisation of ``G_z`` (CasADi's ``ldl``, written into the generated C with the
pattern's symbolic analysis) and one more evaluation at ``z^*``. Its Jacobian comes from the
implicit form's Jacobian blocks at ``z^*`` and the same factorisation, without differentiating
through the solve (the dense tensor ``dM/dq`` never appears):

.. math::

    \\frac{\\partial F}{\\partial y} = \\mathrm{ode}_y - \\mathrm{ode}_z\\, G_z^{-1}\\, \\mathrm{alg}_y,
    \\qquad y = t, x, p.

The generated code holds the implicit form's cell functions once, called by both, so it stays
as compact as the implicit form's. The work of the hub torque, the implicit form's last state,
is the explicit form's quadrature; the energy the damping took (a damped model's) stays a state,
its rate the power the damping takes.

The flat explicit form's Jacobian (:func:`flat_jacobian`) is formed the same way, from the
flat equations: with ``a = M^-1 f`` and the residual ``r(x, t, a) = M a - f``,
``da/dy = -M^-1 dr/dy``.
"""

from __future__ import annotations

import casadi as ca
import numpy as np


def solved_explicit(implicit) -> dict:
    """The fields of the explicit :class:`~symbeam.assembly.dae.SystemDAE` solved from ``implicit``
    (a :class:`~symbeam.assembly.dae.SystemDAE` assembled from cells, ``jacobian`` set, whose algebraic
    variables are the accelerations alone).

    Returns a dict for :func:`dataclasses.replace`: ``dae`` (``MX``: ``x``, ``p``, ``t``,
    ``ode``, ``quad``), ``n_x``, ``x_names``, ``x_scale``, ``readout`` and ``jacobian``, the
    latter with the implicit form's signature ``(t, x, z, p, alg) -> jac_ode_t, ...,
    jac_alg_p`` (``z`` and ``alg`` empty)."""
    dae_i, jac_i = implicit.function(), implicit.jacobian
    nx = implicit.n_x - 1                                  # without the work, the last state
    t, x, p = ca.MX.sym("t"), ca.MX.sym("x", nx), ca.MX.sym("p", len(implicit.p_names))
    z, ode, alg, jac = solve_accelerations(dae_i, jac_i, t, x, p)
    # jac_*: the blocks d(ode, alg)/d(t, x, z, p) of the implicit form at z*
    names = ["t", "x", "z", "p"]
    blocks = dict(zip(jac_i.name_out(), jac))
    # ode = (q', a, work') with a = z[inv]: the accelerations' rows of dF/dy are dz*/dy in the
    # natural order, the other rows ode_y's alone; solved in the natural order (M's own,
    # symmetric), one solve for alg_t, alg_x (without the work) and alg_p, everything dense
    # (M^-1 couples every coordinate), so that no dense pattern is written into the code
    inv = np.argsort(implicit.z_order).tolist()
    k = len(implicit.energy_states)                        # the energy the damping took: after a
    n_a = len(inv)
    first, last = nx - k - n_a, nx - k
    d, rng = implicit.dae, np.random.default_rng(0)
    probe = rng.normal(size=n_a)
    picked = dae_i(0.3, 1e-3 * rng.normal(size=nx + 1), probe, np.ones(len(implicit.p_names)), [])[0][first:last]
    if ca.depends_on(d["ode"][:first], d["z"]) or not np.array_equal(np.asarray(picked).ravel(), probe[inv]):
        raise ValueError("implicit: its ode must see the accelerations only as x' = (q', a, energy', work'), "
                         "a = z[inv]")
    ay = [blocks["jac_alg_t"][inv, :], blocks["jac_alg_x"][inv, :nx], blocks["jac_alg_p"][inv, :]]
    M = blocks["jac_alg_z"][inv, inv]
    dz = ca.horzsplit(-ca.solve(M, ca.densify(ca.horzcat(*ay)), "ldl"),
                      np.cumsum([0] + [a.size2() for a in ay]).tolist())
    oy = [blocks["jac_ode_t"][:nx, :], blocks["jac_ode_x"][:nx, :nx], blocks["jac_ode_p"][:nx, :]]
    # the energy's rows (the power the damping takes) see z only through the cells: ode_z dz
    ez = blocks["jac_ode_z"][last:nx, :]
    out = {f"jac_ode_{v}": ca.densify(o) + ca.vertcat(ca.DM.zeros(first, d.size2()), d,
                                                    ca.mtimes(ez, d[implicit.z_order.tolist(), :]))
           for v, o, d in zip("txp", oy, dz)}
    outs = [out.get(f"jac_ode_{v}", ca.MX(nx, 0)) for v in names] + \
        [ca.MX(0, n) for n in (1, nx, 0, p.numel())]
    zs, algs = ca.MX.sym("z", 0, 1), ca.MX.sym("alg", 0, 1)
    jacobian = ca.Function("explicit_jacobian", [t, x, zs, p, algs], outs, names + ["alg"],
                           [f"jac_{o}_{v}" for o in ("ode", "alg") for v in names])
    read = implicit.readout.call([t, ca.vertcat(x, 0), z, p])
    readout = ca.Function("readout", [t, x, zs, p], read, ["t", "x", "z", "p"], implicit.readout.name_out())
    dae = {"x": x, "p": p, "t": t, "ode": ode[:nx], "quad": ode[nx]}
    return dict(dae=dae, n_x=nx, x_names=implicit.x_names[:-1], x_scale=implicit.x_scale[:-1], readout=readout,
                jacobian=jacobian, n_z=0, z_order=None, cache={})


def solve_accelerations(dae_i: ca.Function, jac_i: ca.Function, t, x, p):
    """``z* = -G_z^-1 alg(t, x, 0)`` and, at ``z*``, the implicit form's ``ode``, ``alg`` and
    Jacobian blocks (``MX`` expressions of ``t``, ``x`` without the work, ``p``)."""
    xi = ca.vertcat(x, 0)
    nz = dae_i.nnz_in("z")
    zero = ca.DM.zeros(nz)
    _, alg0, _, _ = dae_i.call([t, xi, zero, p, ca.MX(0, 1)])
    Gz = jac_i.call([t, xi, zero, p, alg0])[jac_i.name_out().index("jac_alg_z")]
    z = -ca.solve(Gz, alg0, "ldl")
    ode, alg, _, _ = dae_i.call([t, xi, z, p, ca.MX(0, 1)])
    jac = jac_i.call([t, xi, z, p, alg])
    return z, ode, alg, jac


def accelerations_only(implicit) -> bool:
    """Whether the algebraic variables of ``implicit`` (assembled from cells) are the
    accelerations alone (no running sums): then its algebraic equations are linear in them."""
    # x = (q, v, energy, work) under a torque (n_a = n), (theta, q_f, v_f, energy, work) prescribed (n_a = n - 1)
    n = implicit.n_x - 1 - len(implicit.energy_states)
    n_a = n // 2 if implicit.kind == "torque" else (n - 1) // 2
    return implicit.jacobian is not None and implicit.n_z == n_a


def flat_jacobian(eom, coordinates: tuple, flat, dissipation=None) -> ca.Function:
    """The Jacobian blocks of the flat explicit form ``flat`` (a :class:`~symbeam.assembly.dae.SystemDAE`
    without them), with the signature of :func:`solved_explicit`'s: ``(t, x, z, p, alg) ->
    jac_ode_t, ..., jac_alg_p`` (``z``, ``alg`` empty), by ``da/dy = -M^-1 dr/dy`` (the dense
    ``dM/dq`` tensor never appears).

    ``eom``: the model's :class:`~symbeam.model.lagrange.EquationsOfMotion`; ``coordinates``: what
    :func:`symbeam.assembly.dae.coordinates` gives in ``SX`` (the flat form's own symbols);
    ``dissipation``: a damped model's ``(q, qd, p) -> power``, the rate of the energy the damping
    took (its states after the coordinates and rates), else ``None``.
    """
    x, t, P, pmod, drv, q, qd, alpha = coordinates
    n = q.numel()
    if flat.kind == "prescribed":
        a = ca.SX.sym("a", n - 1)
        r = eom.residual(q, qd, ca.vertcat(alpha, a), 0, pmod)[1:]
        M = eom.mass_matrix(q, qd, pmod)[1:, 1:]
        structural = ca.vertcat(drv, x[n:])            # theta' = Omega(t), q_f' = v_f
    else:
        a = ca.SX.sym("a", n)
        r = eom.residual(q, qd, a, drv, pmod)
        M = eom.mass_matrix(q, qd, pmod)
        structural = qd
    power = [dissipation(q, qd, pmod)] if dissipation is not None else []
    extra = [ca.jacobian(e, v) for e in power for v in (x, t, P)]
    pieces = ca.Function("pieces", [x, t, P, a],
                         [M, *(ca.jacobian(e, v) for e in (r, structural) for v in (x, t, P)), *extra])
    nx, nq = flat.n_x, x.numel()
    tm, xm, pm = ca.MX.sym("t"), ca.MX.sym("x", nx), ca.MX.sym("p", P.numel())
    zm, algm = ca.MX.sym("z", 0, 1), ca.MX.sym("alg", 0, 1)
    ode = flat.function()(tm, xm, zm, pm, ca.MX(0, 1))[0]
    Mm, rx, rt, rp, sx, st, sp, *ex = pieces(xm[:nq], tm, pm, ode[nq - a.numel():nq])
    solve = lambda b: -ca.solve(Mm, ca.densify(b), "ldl")      # da/dv = -M^-1 dr/dv
    jx, jt, jp = ca.vertcat(sx, solve(rx), *ex[0:1]), ca.vertcat(st, solve(rt), *ex[1:2]), \
        ca.vertcat(sp, solve(rp), *ex[2:3])
    jx = ca.horzcat(jx, ca.MX(jx.size1(), nx - nq))             # nothing depends on the spent energy
    names = ["t", "x", "z", "p"]
    outs = [jt, jx, ca.MX(nx, 0), jp] + [ca.MX(0, v.numel()) for v in (tm, xm, zm, pm)]
    return ca.Function("explicit_jacobian", [tm, xm, zm, pm, algm], outs, names + ["alg"],
                       [f"jac_{o}_{v}" for o in ("ode", "alg") for v in names])
