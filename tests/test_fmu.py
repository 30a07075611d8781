"""The FMU of the explicit form (symbeam.codegen.fmu): its derivatives and outputs as FMPy reads them."""

from __future__ import annotations

import ctypes

import numpy as np
import pytest

from symbeam import HubBeamModel, SpinUp
from symbeam.codegen.generate import find_compiler, functions
from symbeam.assembly.dae import system
from symbeam.codegen.fmu import fmi3_include, write_fmu

fmpy = pytest.importorskip("fmpy", reason="FMPy (the FMI 3 headers and an FMU importer) is not installed")
pytestmark = pytest.mark.skipif(find_compiler() is None or fmi3_include() is None,
                                reason="no C compiler or no FMI 3 headers")


def _ptr(a):
    return a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))


def test_fmu_derivatives_are_the_flat_explicit_form(tmp_path):
    """FMI 3.0 model exchange: at a deformed, moving state and with a tunable parameter set
    through FMI (E = 50 GPa), the FMU's state derivatives and tip outputs equal the flat
    derivation's M^-1 f (an SX mass matrix of its own) to roundoff."""
    from fmpy import extract, read_model_description
    from fmpy.fmi3 import FMU3Model
    model, drive = HubBeamModel.build("nspim", 4), SpinUp(4.0, 15.0)
    path = write_fmu(model, drive, tmp_path / "nspim4")
    md = read_model_description(str(path))
    assert md.fmiVersion == "3.0" and md.modelExchange is not None
    refs = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU3Model(guid=md.guid, unzipDirectory=extract(str(path)), modelIdentifier=md.modelExchange.modelIdentifier,
                    instanceName="test")
    fmu.instantiate()
    try:
        fmu.enterInitializationMode()
        fmu.setFloat64([refs["E"]], [50e9])
        fmu.exitInitializationMode()
        fmu.enterContinuousTimeMode()
        flat = system(model, drive, "explicit")
        gen = functions(flat)
        P = flat.parameters(model, drive)
        P[flat.p_names.index("E")] = 50e9
        n = md.numberOfContinuousStates
        assert n == flat.n_x
        for t, x in ((3.3, np.random.default_rng(1).normal(0, 2e-2, n)), (16.0, np.random.default_rng(2).normal(0, 1e-1, n))):
            fmu.setTime(t)
            fmu.setContinuousStates(_ptr(x), n)
            der = np.zeros(n)
            fmu.getContinuousStateDerivatives(_ptr(der), n)
            ref = np.asarray(gen.helpers[0](t, x, P)).ravel()
            assert np.abs(der - ref).max() <= 1e-11 * np.abs(ref).max()
            tip = fmu.getFloat64([refs["tip_ux"], refs["tip_uy"], refs["tip_vy"]])
            want = [float(v) for v in gen.helpers[2](t, x, P)]
            np.testing.assert_allclose(tip, want, rtol=1e-12, atol=1e-15)
    finally:
        fmu.terminate()
        fmu.freeInstance()


def test_a_3d_fmu_outputs_the_flapwise_tip_of_the_run(tmp_path):
    """A 3-D model under gravity along the hub axis, precone as a tunable parameter: the FMU's
    ``tip_uz`` and ``tip_vz`` over 1.5 s (FMPy's CVODE) are symbeam's run of the same model."""
    from fmpy import simulate_fmu
    from symbeam import Beam, simulate
    beam = Beam.named("wu-haug").replace(gravity_z=-9.81, precone=0.05)
    model, drive = HubBeamModel.build("nspim", 5, beam, dims=3), SpinUp(4.0, 15.0)
    path = write_fmu(model, drive, tmp_path / "spatial5")
    out = simulate_fmu(str(path), stop_time=1.5, output_interval=0.005, output=["tip_uz", "tip_vz"],
                       relative_tolerance=1e-9)[::50]       # (CVODE's default of 500 steps an output)
    ref = simulate(model, drive, t_end=1.5, dt=0.005, rtol=1e-9, atol=1e-11, progress=False)
    uz, vz = ref["tip_uz"][::50], ref["tip_vz"][::50]
    assert np.allclose(out["tip_uz"], uz, rtol=1e-4, atol=1e-6) and uz[-1] < -0.1
    assert np.allclose(out["tip_vz"], vz, rtol=1e-3, atol=1e-5)
