# expect: 7:13: model.B.1.0: evaluates to 1e+300: entries must be finite and at most 1e+12 in magnitude
name: base
model:
  states: [x, y]
  inputs: [u]
  A: [[1, 0.1], [0, 1]]
  B: [[0], [1e300]]
constraints:
  states: {lower: [-1, -1], upper: [1, 1]}
  inputs: {lower: [-1], upper: [1]}
target: {center: [0, 0], radius: 0.1}
initial: {point: [0.5, 0]}
specification: {max_steps: 5}
