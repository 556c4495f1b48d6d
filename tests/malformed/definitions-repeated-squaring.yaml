# expect: 14:9: model.definitions.d7: degree about 128 with its definitions expanded, beyond the limit of 64 (products of definitions multiply degrees)
name: base
model:
  states: [x, y]
  inputs: [u]
  definitions:
    d0: 1+0.001*x
    d1: d0*d0
    d2: d1*d1
    d3: d2*d2
    d4: d3*d3
    d5: d4*d4
    d6: d5*d5
    d7: d6*d6
    d8: d7*d7
    d9: d8*d8
    d10: d9*d9
    d11: d10*d10
    d12: d11*d11
    d13: d12*d12
    d14: d13*d13
    d15: d14*d14
    d16: d15*d15
    d17: d16*d16
    d18: d17*d17
  A: [[1, 0.1], [0, 1]]
  B: [[0], ['0.1*d18']]
constraints:
  states: {lower: [-1, -1], upper: [1, 1]}
  inputs: {lower: [-1], upper: [1]}
target: {center: [0, 0], radius: 0.1}
initial: {point: [0.5, 0]}
specification: {max_steps: 5}
