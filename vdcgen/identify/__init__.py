"""System identification of the rigid bodies' inertial parameters: the identifiable (base)
combinations of the machine's θ (`base`), the excitation trajectory that makes them well
determined (`fourier`, `excite`, `trajectory`; `vdcgen excite`, docs/identify.md)."""
