"""vdcgen: spec → VDC model → symbolic expressions → CasADi and C → closed-loop simulation."""
__version__ = "0.1.0"


def load(path):
    """Load a spec file and return its VDC `Model`."""
    from .model import Model
    from .spec import load_spec
    return Model(load_spec(path))


__all__ = ["load", "__version__"]
