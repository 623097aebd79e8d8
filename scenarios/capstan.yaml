# Friction: a rope over a fixed drum (the capstan, Euler-Eytelwein). A rope (steel wire,
# d = 2 mm) hangs over a drum of radius R = 0.1 m, wrap angle pi; one end carries a dead load
# T1 = 100 N, the other is held, then pulled down 20 mm so that the rope slides over the drum
# and lifts the load. Sliding, the held end carries T2 = T1 exp(mu theta):
#   mu = 0.3, theta = pi:  T2 = 100 x exp(0.3 pi) = 256.63 N   (frictionless: T2 = T1).
# While the load is first hung, the rope's own stretch (about 1 mm) slides it towards the load, so
# friction already acts, the other way: the held end carries T1 exp(-mu theta) = 38.97 N.
# The rope is a body of its diameter, the drum a cylinder obstacle with Coulomb friction
# (lagged, physics.contact); its bending stiffness is small beside T R^2 (E I / (T1 R^2) =
# 0.008), which lowers T2 by about 0.2 % (measured 256.1 N).
# The rope is three rods pinned end to end: a leg, the wrap and a leg, laid on the drum at
# the barrier's reach (1 % of d) above it.
name: capstan
description: A rope pulled over a drum with friction holds T2 = T1 exp(mu theta) (contact with friction; closed-form check).

materials:
  wire: {E: 1.0e10, density: 0}
sections:
  rope: {type: circle, d: 0.002}

geometry:
  rods:
    - {name: left, material: wire, section: rope, line: {start: [-0.10101, 0, -0.3], end: [-0.10101, 0, 0]},
       segments: 60, rest: straight}
    - {name: wrap, material: wire, section: rope, segments: 64, rest: straight,
       arc: {centre: [0, 0, 0], radius: 0.10101, start_angle: 180, end_angle: 0, plane: xz}}
    - {name: right, material: wire, section: rope, line: {start: [0.10101, 0, 0], end: [0.10101, 0, -0.3]},
       segments: 60, rest: straight}

contact:
  obstacles:
    - {name: drum, type: cylinder, point: [0, 0, 0], axis: [0, 1, 0], radius: 0.1, friction: 0.3}

solver:
  method: newton
  tol: 1.0e-8

recording:
  record_every: 5

stages:
  - name: hang
    description: The rope pinned end to end, held at its right end, the load on its left end; as the rope stretches it slides towards the load, and friction holds part of it.
    actions:
      - {action: join, a: [left.end, wrap.end], b: [wrap.start, right.start]}
      - {action: pin, nodes: all, axes: y}           # the scene is planar (xz)
      - {action: pin, nodes: right.end}
      - {action: load, nodes: left.start, force: [0, 0, -100], name: T1}
    expect:
      - {check: converged}
      - {check: no_clash}
      # T1 exp(-mu pi); the rope's bending stiffness, larger beside this smaller tension, adds about 0.9 %
      - {check: reaction_sum, nodes: right.end, axis: z, value: -38.97, tol: 0.78}

  - name: pull
    description: The held end pulled down 20 mm; the rope slides over the drum and lifts the load.
    actions:
      - {action: move, nodes: right.end, by: [0, 0, -0.02]}
    expect:
      - {check: converged}
      - {check: no_clash}
      - {check: reaction_sum, nodes: right.end, axis: z, value: -256.63, tol: 2.57}   # T1 exp(mu pi), 1 %
