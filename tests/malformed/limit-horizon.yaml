# expect: 52:16: mpc.horizon: 1000000 is beyond the hard limit of 10000 (see Limits in scenarios/README.md)
# Water heater of the pasteurization plant (paper, Section 5.1, Eq. (19)).
# Every number is the paper's unless a comment says otherwise.
name: pasteurization-heater-10-steps
description: >
  Heater (x_p) and holding tube (x_d) temperatures, scheduled by the hot-water flow F_h.
  Faults limit the heating power P. Specification: reach the target within 10 samples (600 s).
model:
  time: continuous
  discretization: euler          # "discretized by Euler method"
  sample_time: 60.0              # T = 60 s
  states:
    - {name: x_p, unit: degC}    # heater temperature
    - {name: x_d, unit: degC}    # holding-tube temperature
  inputs:
    - {name: P, unit: W}         # heating power
  disturbances:
    - {name: T_iw, unit: degC}   # inlet water temperature
  definitions:                   # the paper's quartic fits in F_h (ml/min)
    k_d: "-1.3035e-11*F_h**4 + 2.1189e-8*F_h**3 - 1.3487e-5*F_h**2 + 0.0044*F_h + 0.2127"
    k_p: "1.3426e-12*F_h**4 - 2.3729e-9*F_h**3 + 1.6624e-6*F_h**2 - 0.0006*F_h + 0.1189"
    z_d: "3.8483e-8*F_h**4 - 6.7677e-5*F_h**3 + 0.0471*F_h**2 - 16.8007*F_h + 3303.7905"
    z_p: "3.8483e-8*F_h**4 - 6.7677e-5*F_h**3 + 0.0471*F_h**2 - 16.8007*F_h + 3303.7905"
  # Eq. (19) as we read it (design §5): two decoupled first-order lags,
  # x_p' = -x_p/z_p + (k_p/z_p) P,  x_d' = -x_d/z_d + (k_d/z_d) T_iw
  A: [["-1/z_p", 0], [0, "-1/z_d"]]
  B: [["k_p/z_p"], [0]]
  Bd: [[0], ["k_d/z_d"]]
parameters:
  F_h: {range: [100, 600], points: 26, unit: ml/min}   # "F_h is considered to vary in [100, 600]"
constraints:
  states: {lower: [-100, -100], upper: [100, 100]}     # X0 = 0 (+) 100 B^2, the kernel's initial set
  inputs: {lower: [0], upper: [2000]}                  # healthy P in [0, 2000] W
  disturbances: {value: [20]}                          # T_iw = 20 degC
faults:
  - name: P-max-500
    strategy: accommodation
    inputs: {P: [0, 500]}                              # fault scenario 1
    expect: not_tolerant                               # paper: not tolerable in 10 steps
  - name: P-max-1000
    strategy: accommodation
    inputs: {P: [0, 1000]}                             # fault scenario 2
    expect: tolerant                                   # paper: tolerable in 10 steps
# Target: x_p = 20 +/- 0.1 as in the paper. x_d is not actuated ("not important in our
# analysis"): it gets the whole state range, or the uncontrolled x_d would decide the verdict.
target: {lower: [19.9, -100], upper: [20.1, 100]}
initial: {point: [10, 14]}                             # y = [10, 14]
reference: [20, 14]
specification: {max_steps: 10, alpha: 0.2}
analysis: {semantics: varying, reduction: girard, order: 20, max_iterations: 100}
healthy: {expect: tolerant}
mpc: {horizon: 1000000, Q: [1, 0], R: [1.0e-6], duration: 1800}
