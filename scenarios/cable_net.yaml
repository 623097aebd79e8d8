# A small flat cable net, 4 m x 4 m on a 1 m grid: three steel ropes each way
# (A = 100 mm2, E = 150 GPa: EA = 15 MN), anchored at 12 edge points and
# crossing at 9 clamps. The anchors are pulled 4 mm outward, pretensioning every
# rope to T = EA x 8 mm / 4 m = 30 kN, then a 5 kN point load hangs at the
# centre crossing.
# No bending terms: every rope segment between crossings is a one-segment rod
# (an axial spring; a rod of one segment has no bending hinge) and the
# crossings are pin joints (`join ... within`). The segments stay in tension
# throughout (tests/golden/cable_net.json: axial_min > 0), so they act as
# cables; the format makes nodes only from rods, so the net is not built from
# `cables:`.
# Checks (exact statics, no closed form for the loaded net):
# - pretension: the three west anchors pull along x with 3 T, between
#   3 EA x 8 mm / 4 m = 90 kN (rigid crossings) and 3 EA x 8 mm / 4.3 m
#   = 83.72 kN (each pin joint a spring of 10 x one segment's EA / l, the
#   softest the joints are made; three in series per rope); measured 86.84 kN;
# - load: the vertical reactions carry the 5 kN, and by symmetry the centre
#   crossing moves straight down (x = y = 2 m, to 0.1 mm: the loaded node is
#   one of the four coincident nodes of the crossing, held to the others by the
#   pin-joint springs, which stretch by 0.06 mm). Measured sag 55.3 mm; rope
#   forces 29.6 to 34.9 kN.
name: cable_net
description: Pretensioned flat cable net (axial members only) under a point load at the centre.

materials:
  rope: {E: 150.0e9, density: 7850}
sections:
  rope: {type: area, A: 1.0e-4}

geometry:
  rods:   # rope X<j> runs along x at y = j, rope Y<i> along y at x = i; one rod per 1 m segment
    - {name: X1, material: rope, section: rope, line: {start: [0, 1, 0], end: [1, 1, 0]}, segments: 1, array: {count: 4, step: [1, 0, 0]}}
    - {name: X2, material: rope, section: rope, line: {start: [0, 2, 0], end: [1, 2, 0]}, segments: 1, array: {count: 4, step: [1, 0, 0]}}
    - {name: X3, material: rope, section: rope, line: {start: [0, 3, 0], end: [1, 3, 0]}, segments: 1, array: {count: 4, step: [1, 0, 0]}}
    - {name: Y1, material: rope, section: rope, line: {start: [1, 0, 0], end: [1, 1, 0]}, segments: 1, array: {count: 4, step: [0, 1, 0]}}
    - {name: Y2, material: rope, section: rope, line: {start: [2, 0, 0], end: [2, 1, 0]}, segments: 1, array: {count: 4, step: [0, 1, 0]}}
    - {name: Y3, material: rope, section: rope, line: {start: [3, 0, 0], end: [3, 1, 0]}, segments: 1, array: {count: 4, step: [0, 1, 0]}}

node_sets:
  west: [X1_0.start, X2_0.start, X3_0.start]
  east: [X1_3.end, X2_3.end, X3_3.end]
  south: [Y1_0.start, Y2_0.start, Y3_0.start]
  north: [Y1_3.end, Y2_3.end, Y3_3.end]
  anchors: [west, east, south, north]
  centre: X2_1.end

solver:
  method: newton
  tol: 1.0e-10

recording:
  record_every: 0

stages:
  - name: assemble
    description: Crossing clamps (pin joints) and anchors.
    actions:
      - {action: join, nodes: all, within: 0.001, name: clamps}
      - {action: pin, nodes: anchors}

  - name: pretension
    description: Every anchor pulled 4 mm outward.
    actions:
      - {action: move, nodes: west, by: [-0.004, 0, 0]}
      - {action: move, nodes: east, by: [0.004, 0, 0]}
      - {action: move, nodes: south, by: [0, -0.004, 0]}
      - {action: move, nodes: north, by: [0, 0.004, 0]}
    expect:
      - {check: converged}
      - {check: reaction_sum, nodes: west, axis: x, min: -90000, max: -83721}
      - {check: reaction_sum, axis: x, value: 0, tol: 1.0e-4}

  - name: point-load
    description: 5 kN downward at the centre crossing.
    actions:
      - {action: load, nodes: centre, force: [0, 0, -5000]}
    expect:
      - {check: converged}
      - {check: reaction_sum, axis: z, value: 5000, tol: 1.0e-4}
      - {check: position, node: centre, axis: x, value: 2.0, tol: 1.0e-4}
      - {check: position, node: centre, axis: y, value: 2.0, tol: 1.0e-4}
