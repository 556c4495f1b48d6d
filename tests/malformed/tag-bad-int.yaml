# expect: 11:28: analysis.witness_starts: not a valid YAML int: 'abc'
name: base
model:
  states: [x, y]
  inputs: [u]
  A: [[1, 0.1], [0, 1]]
  B: [[0], [0.1]]
constraints:
  states: {lower: [-1, -1], upper: [1, 1]}
  inputs: {lower: [-1], upper: [1]}
analysis: {witness_starts: !!int abc}
target: {center: [0, 0], radius: 0.1}
initial: {point: [0.5, 0]}
specification: {max_steps: 5}
