# expect: 17:11: analysis: estimated work
# Each size within its default limit, their product not: 9000 enclosure cells x 2000 steps.
name: work-product
model:
  states: [x, y]
  inputs: [u]
  A: [[1, 0.1], [0, 1]]
  B: [[0], [p]]
parameters:
  p: {range: [0.5, 1], points: 1001}
constraints:
  states: {lower: [-1, -1], upper: [1, 1]}
  inputs: {lower: [-1], upper: [1]}
target: {center: [0, 0], radius: 0.1}
initial: {point: [0.5, 0]}
specification: {max_steps: 20}
analysis: {cell_refinement: 9, max_iterations: 1000, max_capture_steps: 1000, witness_starts: 64}
