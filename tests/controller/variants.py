"""Spec variants for the controller tests, by key path, so that retuning a spec breaks nothing here."""
import yaml

from vdcgen.model import Model
from vdcgen.spec import parse_spec

from ..conftest import SPECS

DELETE = object()


def variant(spec_name: str, changes: dict) -> Model:
    """Load specs/<spec_name>.yaml, set (or DELETE) values at dotted key paths, build the model.
    A path like "actuators.*.control.rho_friction" applies to every list item."""
    data = yaml.safe_load((SPECS / f"{spec_name}.yaml").read_text())
    for path, value in changes.items():
        _set(data, path.split("."), value)
    return Model(parse_spec(yaml.safe_dump(data, sort_keys=False), f"{spec_name}_variant.yaml"))


def _set(node, keys, value):
    k, rest = keys[0], keys[1:]
    if k == "*":
        for item in node:
            _set(item, rest, value)
        return
    if isinstance(node, list):
        k = int(k)
    if not rest:
        if value is DELETE:
            node.pop(k, None)
        else:
            node[k] = value
        return
    _set(node[k], rest, value)


def covering(spec_name: str, changes: dict, *params) -> Model:
    """variant() with a `retune:` box (absolute, per entry) that holds its own parameters and every
    vector of `params`: a step given those at run time must not refuse them as unverified (the box
    is declared, not verified: write_directory does not run compile's verification)."""
    import numpy as np

    from vdcgen.controller.params import default_params, param_layout
    model = variant(spec_name, changes)
    lay = param_layout(model)
    P = np.vstack([default_params(model), *params])
    box = {b: [P[:, lay[b]].min(axis=0).tolist(), P[:, lay[b]].max(axis=0).tolist()]
           for b in lay.box.blocks if b != "condition_1"}
    return variant(spec_name, {**changes, "retune": box})
