"""Dynamics primitives below the model: spatial algebra (P-1), (P-2), the rigid body and its derived
regressor (P-17), (P-23), the recursions over the simple oriented graph, frame kinematics, and the
cylinder linkage. CasADi SX for code, sympy where exact proofs are needed."""

BASE = "base"   # the name of the fixed base: the parent of the first joints and a node of the graph
