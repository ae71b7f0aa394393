# The paper's (P-40) result against the contact stiffness (docs/simulation.md, Results; issue 11):
# the three target-impedance cases at k = 1e4 ... 1e6 N/m, with the shipped ramp-tracking filter
# (E-30), the first-order 0.8 Hz low-pass it replaced, and no filter (the paper's controller), each
# with and without the one-sample computation delay. 90 points, about a minute on two cores.
#   vdcgen sweep specs/hydraulic_2dof.yaml specs/sweeps/stiffness-filter.yaml --out report/sweeps/stiffness-filter
description: >-
  (P-40) deviation and X error of impedance-1/2/3 against k, force filter (ramp 2 Hz as shipped,
  first-order 0.8 Hz, none) and computation delay (0, 1 sample); measured force, noise on.
scenario: [impedance-1, impedance-2, impedance-3]
grid:
  contact.k: [1.0e+4, 3.0e+4, 1.0e+5, 3.0e+5, 1.0e+6]
  spec_overrides.contact.force_filter:
    - {cutoff: 2.0, type: ramp, damping: 0.5}     # the shipped scenarios' filter
    - 0.8                                         # first order, 0.8 Hz (before issue 11)
    - none                                        # the paper's controller
  delay: [0, 1]
metrics: [max_force_deviation_N, max_x_error_m, loop_spectral_radius, valve_hf_rms]
