"""VDC model: objects, open chains, VCPs and the simple oriented graph."""
from .graph import ENVIRONMENT, VCP, Graph, SubsystemNode
from .model import Model
from .objects import MovingJoint, RigidObject

__all__ = ["Model", "Graph", "VCP", "SubsystemNode", "RigidObject", "MovingJoint", "ENVIRONMENT"]
