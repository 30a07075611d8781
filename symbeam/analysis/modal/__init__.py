"""Modal analysis about steady spin: relative equilibrium, linearisation, Campbell diagram.

With the hub turning at the constant rate ``theta' = Omega`` (``theta'' = 0``), the
deformation coordinates ``y = (A, B)`` of :class:`~symbeam.model.hub_beam.HubBeamModel` obey the
rows ``1..n`` of the derived equations, ``R(y, y', y''; Omega) = 0``.

1. **Steady state** (relative equilibrium): ``R(y_s, 0, 0; Omega) = 0``, solved by Newton's
   method on the CasADi expressions (exact Jacobian by AD). For a beam spinning in its own
   plane this is the axial stretch ``w1`` under the centrifugal load and no bending offset
   (``B_s = 0`` by the symmetry ``w2 -> -w2``; the solve does not assume it).
2. **Linearisation** by AD about ``y_s``::

       M dy'' + G dy' + K dy = 0,   M = dR/dy'',  G = dR/dy',  K = dR/dy

   ``M`` is the mass matrix, ``G = -G^T`` the gyroscopic (Coriolis) matrix, which couples the
   axial and in-plane bending motions, and ``K = K_e + K_c - Omega^2 M_0`` the stiffness:
   elastic, centrifugal (geometric) stiffening from the foreshortening term ``wc`` (the
   tension ``rho S Omega^2 int_x^L (a + xi + w1) dxi``), and the spin softening
   ``-Omega^2 M_0`` of in-plane motion (:attr:`Linearisation.K_elastic`,
   :attr:`~Linearisation.K_centrifugal`, :attr:`~Linearisation.K_softening`).
3. **Natural frequencies** from the quadratic (gyroscopic) eigenproblem
   ``(-omega^2 M + i omega G + K) phi = 0`` in the state-space form
   ``[[M, 0], [0, K]] lambda z = [[-G, -K], [K, 0]] z``, ``z = (lambda phi, phi)``. With ``M`` and
   ``K`` positive definite the Cholesky-scaled matrix is real skew-symmetric, so the
   eigenvalues ``lambda = +-i omega`` come out exactly imaginary and accurate to
   ``eps * omega_max`` (``scipy.linalg.eigh`` of a Hermitian matrix). Otherwise (a spin rate
   beyond a divergence, or the ``coupling="zero"`` model) the general eigenproblem is solved
   and :attr:`ModalAnalysis.stable` is False. ``gyroscopic=False`` drops ``G`` on request:
   ``K phi = omega^2 M phi``.

Dimensionless form of the literature (Hodges & Rutkowski 1981, Wright et al. 1982, Yoo &
Shin 1998): ``gamma = Omega / omega_ref``, ``omega_bar = omega / omega_ref`` with
``omega_ref = sqrt(E I / (rho S L^4))`` (:attr:`Beam.omega_ref`), hub radius ratio
``delta = a / L``. The model is extensible, so ``omega_bar(gamma, delta)`` also depends
(weakly) on the slenderness ``L sqrt(S / I)`` (754 for the Wu-Haug beam):
:func:`reference_frequencies` is the inextensible limit without the axial coupling.

Modes are classified by where their kinetic energy is: ``"bending"`` when the transverse
field holds at least half of it, else ``"axial"``. The Campbell diagram shows the first
``k`` bending modes (for a fine mesh the first axial mode lies between bending modes 10 and
11 of the Wu-Haug beam).

The parts, one module each: :mod:`~symbeam.analysis.modal.spin` (the model's equations about steady
spin as CasADi Functions), :mod:`~symbeam.analysis.modal.steady` (1), :mod:`~symbeam.analysis.modal.eigen` (2, 3; the families of
:mod:`~symbeam.analysis.modal.families`),
:mod:`~symbeam.analysis.modal.reference` (basis-independent references), :mod:`~symbeam.analysis.modal.studies`
(Campbell diagram and convergence study as sweeps), :mod:`~symbeam.analysis.modal.plots`. Every public
name is importable from ``symbeam.analysis.modal``.

Examples
--------
>>> import numpy as np
>>> from symbeam.analysis.sweep import ModelSpec, model_for
>>> m = modal_analysis(model_for(ModelSpec("fem", 10)), gamma=0.0)
>>> np.round(m.frequencies(3), 3)
array([ 3.516, 22.035, 61.713])
"""

from __future__ import annotations

from .eigen import BENDING_SHARE, Linearisation, ModalAnalysis, linearise, modal_analysis
from .plots import plot_campbell
from .reference import measured_frequency, reference_frequencies
from .spin import SINGLE_THREAD_MAX
from .steady import SteadyState, exact_axial_stretch, steady_state
from .studies import CampbellDiagram, ConvergenceStudy, campbell, convergence_study

__all__ = ["BENDING_SHARE", "SINGLE_THREAD_MAX", "SteadyState", "steady_state", "exact_axial_stretch",
           "Linearisation", "linearise", "ModalAnalysis", "modal_analysis", "reference_frequencies",
           "measured_frequency", "CampbellDiagram", "campbell", "plot_campbell", "ConvergenceStudy",
           "convergence_study"]
