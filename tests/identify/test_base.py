"""The base parameters (E-65), (E-66) against Pinocchio: its own joint torque regressor by the same
QR gives the same rank, and vdcgen's base regressor times the base parameters is pinocchio.rnea."""
import numpy as np
import pinocchio as pin
import pytest

from tests.conftest import SPECS
from vdcgen.identify.base import base_parameters, random_states, reduce, stacked_regressor, theta_vector
from vdcgen.model import Model
from vdcgen.spec import load_spec

KNOWN = {"hydraulic_2dof": 6}     # a planar 2R arm in a vertical plane: ZZ, MX, MY of each link, grouped


@pytest.mark.parametrize("name", ["hydraulic_2dof", "crane_3dof", "serial_6dof"])
def test_base_parameters_against_pinocchio(name):
    model = Model(load_spec(SPECS / f"{name}.yaml"))
    bp = base_parameters(model)
    pm = model.to_pinocchio()
    data = pm.createData()
    Q, dQ, ddQ = random_states(model, 30, seed=7)          # other states than the map was found at
    Wp = np.vstack([pin.computeJointTorqueRegressor(pm, data, q, v, a) for q, v, a in zip(Q, dQ, ddQ)])
    assert reduce(Wp, range(Wp.shape[1])).rank == bp.rank
    if name in KNOWN:
        assert bp.rank == KNOWN[name]
    assert bp.rank < len(bp.names)
    tau = np.concatenate([pin.rnea(pm, data, q, v, a) for q, v, a in zip(Q, dQ, ddQ)])
    W1 = bp.base_regressor(stacked_regressor(model, Q, dQ, ddQ))
    tau_b = W1 @ bp.base_theta(theta_vector(model))
    assert np.max(np.abs(tau_b - tau)) <= 1e-9 * max(1.0, np.max(np.abs(tau)))
    # W_1 has full column rank: the base parameters are identifiable
    assert np.linalg.matrix_rank(W1 / np.linalg.norm(W1, axis=0)) == bp.rank


def test_dependent_columns_are_combinations():
    """Each dependent column of W is the independent ones times K (E-66), at fresh states."""
    model = Model(load_spec(SPECS / "hydraulic_2dof.yaml"))
    bp = base_parameters(model)
    W = stacked_regressor(model, *random_states(model, 10, seed=3))
    assert np.allclose(W[:, bp.dependent], W[:, bp.independent] @ bp.K, atol=1e-9 * np.abs(W).max())
