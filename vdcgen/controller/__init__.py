"""The paper's controller, above the model: the impedance layer (P-29)-(P-33), the local control
of every object with projection (P-22)-(P-25), the hydraulic actuator control, and the step that
composes them in the paper's order, with its fault contract."""
