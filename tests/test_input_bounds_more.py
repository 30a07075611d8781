"""More inputs of physical size: a hub inertia that makes the mass matrix numerically singular
refused naming it and its bound, the hub-rate bound on every beam of a structure, a static
solution past the elastic law's strains flagged."""

import re

import numpy as np
import pytest

from symbeam import Beam, HubBeamModel, simulate
from symbeam.drive import SineTorque
from symbeam.cli import main as cli_main


def test_a_hub_inertia_dwarfing_the_beam_is_refused_naming_it_with_a_bound_that_holds(capsys):
    """J_h = 1e25 makes the hub's row of M 1e25 against the beam's eigenvalues of about 0.02:
    refused as hub_inertia with the largest J_h the mass-matrix condition admits; half that bound
    starts, twice it is refused, so the bound is the one that decides."""
    beam = Beam.named("wu-haug")
    assert cli_main(["torque", "--jh", "1e25", "--nodes", "5", "--t-end", "0.1", "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "hub_inertia=1e+25" in err and "beam's rigid inertia" in err, err
    most = float(re.search(r"J_h at most about (\S+) kg m\^2", err).group(1))
    # the model's beam eigenvalues, computed here: the smallest of M without the hub's row
    model = HubBeamModel.build("nspim", 5, beam)
    z = np.zeros(model.n)
    M = np.array(model.eom.mass_matrix(z, z), dtype=float)
    lo = np.linalg.eigvalsh(M[1:, 1:])[0]
    assert most == pytest.approx(lo / 1e-12, rel=0.02)           # the hub's row at most lo / 1e-12
    res = simulate(HubBeamModel.build("nspim", 5, beam.replace(hub_inertia=0.5 * most)), SineTorque(),
                   t_end=0.01, dt=0.005, progress=False)
    assert np.isfinite(res["theta"]).all()
    with pytest.raises(ValueError, match=r"^hub_inertia=.*J_h at most about"):
        simulate(HubBeamModel.build("nspim", 5, beam.replace(hub_inertia=2 * most)), SineTorque(),
                 t_end=0.01, dt=0.005, progress=False)
