# expect: 6:11: model.A.0.1: evaluates to nan: entries must be finite and at most 1e+12 in magnitude
name: base
model:
  states: [x, y]
  inputs: [u]
  A: [[1, 'sqrt(-1)'], [0, 1]]
  B: [[0], [0.1]]
constraints:
  states: {lower: [-1, -1], upper: [1, 1]}
  inputs: {lower: [-1], upper: [1]}
target: {center: [0, 0], radius: 0.1}
initial: {point: [0.5, 0]}
specification: {max_steps: 5}
