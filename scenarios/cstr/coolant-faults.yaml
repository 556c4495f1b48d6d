# yaml-language-server: $schema=../ftceval.schema.json
# Exothermic CSTR (first-order irreversible A -> B, cooling jacket), the Henson-Seborg example:
# M. A. Henson and D. E. Seborg (eds.), Nonlinear Process Control, Prentice Hall, 1997,
# Chapter 4 (parameter table of the CSTR; the same values in D. E. Seborg, T. F. Edgar,
# D. A. Mellichamp, Process Dynamics and Control, Wiley, Example 2.5 / the "van de Vusse"
# free CSTR exercises). With the coolant at 300 K, C_A = 0.5 mol/L and T = 350 K is a steady
# state (k(350 K) = 1 /min); it is the open-loop *unstable* middle steady state.
name: cstr-coolant-faults
description: >
  Henson-Seborg exothermic CSTR written as dynamics in deviation variables around the
  unstable steady state (C_A, T, T_c) = (0.5 mol/L, 350 K, 300 K); the coolant temperature
  T_c is the input. A weak coolant valve (loss of effectiveness on the absolute T_c) is
  tolerable; a valve stuck at the nominal 300 K is not: the reactor drifts away from the
  unstable steady state.
model:
  time: continuous
  discretization: euler
  sample_time: 0.02             # min (1.2 s; 0.05 min is too coarse for forward Euler at 380 K)
  states:
    - {name: cA, unit: mol/L}   # C_A - 0.5
    - {name: tR, unit: K}       # T - 350
  inputs:
    - {name: tC, unit: K}       # T_c - 300
  constants:
    q: 100                      # feed flow, L/min
    V: 100                      # volume, L
    CAf: 1.0                    # feed concentration, mol/L
    Tf: 350                     # feed temperature, K
    rho: 1000                   # density, g/L
    Cp: 0.239                   # heat capacity, J/(g K)
    dH: -5.0e+4                 # heat of reaction, J/mol
    ER: 8750                    # activation energy over R, K
    k0: 7.2e+10                 # pre-exponential factor, 1/min
    UA: 5.0e+4                  # heat transfer coefficient times area, J/(min K)
    CA0: 0.5                    # the operating point (also in operating_point below)
    T0: 350
    Tc0: 300
  definitions:
    CA: "CA0 + cA"
    T: "T0 + tR"
    rate: "k0*exp(-ER/T)*CA"    # reaction rate, mol/(L min)
  dynamics:
    cA: "q/V*(CAf - CA) - rate"
    tR: "q/V*(Tf - T) + (-dH)/(rho*Cp)*rate + UA/(V*rho*Cp)*(Tc0 + tC - T)"
  operating_point: {states: [0.5, 350], inputs: [300]}
constraints:
  # absolute values (translated by the operating point)
  states: {lower: [0.0, 320], upper: [1.0, 380]}
  inputs: {lower: [270], upper: [330]}
faults:
  - name: weak-coolant
    description: "the coolant loop delivers 95 % of the commanded absolute temperature"
    strategy: effectiveness
    effectiveness: {tC: 0.95}
    expect: tolerant            # a verified witness (tests/test_dynamics_scenarios.py)
  - name: stuck-coolant
    description: "the coolant valve is stuck: T_c = 300 K, the steady-state value"
    strategy: accommodation
    inputs: {tC: [300, 300]}
    # the backward sets prove 38 steps, the forward prover every N up to 49 (the coolant
    # is stuck: one enclosure of the unique trajectory decides every N);
    # the truth (the unique trajectory misses the target) is checked in arb arithmetic in
    # tests/test_dynamics_scenarios.py
    expect: not_tolerant
target: {center: [0.5, 350], radius: [0.02, 1.0]}
initial: {point: [0.55, 345]}
specification: {max_steps: 40}
analysis:
  {semantics: varying, max_capture_steps: 50,
   # boxes per horizon of the forward prover (its states confined to the backward basins):
   # weak N = 16 is proven in 25 boxes; N = 17 would take 135 (weak [18, 19]) at about 4 s
   # more over the three cases, healthy N = 12 is open after 627 and weak N = 18 after
   # 1,579; a box budget and a generous clock make the figures the same on any machine
   prover: {max_boxes: 32, max_seconds: 300}}
healthy: {expect: tolerant}
mpc: {horizon: 10, Q: [100, 1], R: [0.01], duration: 2.0}
