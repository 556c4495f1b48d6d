# expect: 7:19: model.discretization: zero-order hold is not supported for a quasi-LPV model (states appear in the matrices): use euler, or discretise by hand and give time: discrete
name: base
model:
  states: [x, y]
  inputs: [u]
  time: continuous
  discretization: zoh
  sample_time: 0.1
  A: [[0, 1], [0, 'x']]
  B: [[0], [1]]
constraints:
  states: {lower: [-1, -1], upper: [1, 1]}
  inputs: {lower: [-1], upper: [1]}
target: {center: [0, 0], radius: 0.1}
initial: {point: [0.5, 0]}
specification: {max_steps: 5}
