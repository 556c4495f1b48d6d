# expect: 18:8: sweep: estimated work
# The sweep block asks for a severity x max_steps map of 200 x 501 assessments.
name: sweep-map
model:
  states: [p, s]
  inputs: [f]
  A: [[1, 1], [0, 1]]
  B: [[0.5], [1]]
constraints:
  states: {lower: [-10, -3], upper: [10, 3]}
  inputs: {lower: [-1], upper: [1]}
faults:
  - {name: half-effective, strategy: effectiveness, effectiveness: {f: 0.5}}
target: {center: [0, 0], radius: 0.25}
initial: {point: [4, 0]}
specification: {max_steps: 8}
analysis: {max_capture_steps: 500}
sweep: {fault: half-effective, input: f, kind: effectiveness, mildest: 1, harshest: 0, points: 200, max_steps: [0, 500]}
