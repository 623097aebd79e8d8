# Erecting an elastic gridshell the way the Mannheim Multihalle lattice was
# built (Frei Otto, Happold/Liddell, 1975): a flat square lattice of timber laths,
# 8 m x 8 m on a 2 m grid (5 x 5 timber laths of 50 x 16 mm), the
# laths sharing a pin joint at every crossing, is laid flat; the ends of the
# interior laths are pinned and pushed 0.5 m inward on all four sides, so the
# lattice buckles upward (a small dome-shaped hint picks the direction) and
# rises into a shell; then its own weight acts. The edge laths stay straight
# (their pinned nodes move together) and the corners are free.
# The pin-jointed lattice has almost no shear stiffness (Newton reports its
# loaded equilibrium UNSTABLE without bracing), so, as at Mannheim, diagonal
# steel ties are added across every cell at their erected length before the
# weight acts (tension-only, massless here).
# No closed form: the checks are statics and symmetry.
# - weight: 10 laths x 8 m x 0.05 x 0.016 m x 500 kg/m3 x 9.81 = 313.92 N on the supports;
# - the lattice and its supports are symmetric about x = 4 m and y = 4 m, so
#   the crown crossing stays above the centre (x = y = 4 m);
# - bending stays below the timber's strength (utilisation < 1; measured 0.87,
#   the crown rises 1.63 m). The bending model is isotropic (no strong axis, no
#   torsion), so in-plane bending of the laths is taken with the weak-axis I.
name: gridshell_erection
description: Flat pin-jointed lattice pushed in at its boundary so it rises into a gridshell (Mannheim Multihalle erection), then self-weight.

materials:
  timber: {E: 10.0e9, density: 500, strength: 40.0e6}
  steel: {E: 160.0e9, density: 0}
sections:
  lath: {type: rectangle, b: 0.05, t: 0.016}
  tie: {type: area, A: 2.0e-5}

geometry:
  grids:
    - name: lattice
      material: timber
      section: lath
      u: [8, 0, 0]
      v: [0, 8, 0]
      rods_u: 5
      rods_v: 5
      segments_between: 2
      rest: straight

node_sets:
  west: [lattice_u1.start, lattice_u2.start, lattice_u3.start]
  east: [lattice_u1.end, lattice_u2.end, lattice_u3.end]
  south: [lattice_v1.start, lattice_v2.start, lattice_v3.start]
  north: [lattice_v1.end, lattice_v2.end, lattice_v3.end]
  crown: {near: [4, 4, 0]}

solver:
  method: newton
  tol: 1.0e-9
  max_iter: 200

recording:
  record_every: 0

stages:
  - name: lay-flat
    description: The lattice flat on the ground; the ends of the interior laths pinned.
    actions:
      - {action: pin, nodes: [west, east, south, north], name: edge-supports}

  - name: push-up
    description: Boundary supports pushed 0.5 m inward on all four sides; the lattice rises into a shell.
    actions:
      - {action: imperfection, nodes: lattice_u1, direction: [0, 0, 1], amplitude: 0.05}
      - {action: imperfection, nodes: lattice_u2, direction: [0, 0, 1], amplitude: 0.05}
      - {action: imperfection, nodes: lattice_u3, direction: [0, 0, 1], amplitude: 0.05}
      - {action: imperfection, nodes: lattice_v1, direction: [0, 0, 1], amplitude: 0.05}
      - {action: imperfection, nodes: lattice_v2, direction: [0, 0, 1], amplitude: 0.05}
      - {action: imperfection, nodes: lattice_v3, direction: [0, 0, 1], amplitude: 0.05}
      - {action: move, nodes: west, by: [0.5, 0, 0], increments: 5}
      - {action: move, nodes: east, by: [-0.5, 0, 0], increments: 5}
      - {action: move, nodes: south, by: [0, 0.5, 0], increments: 5}
      - {action: move, nodes: north, by: [0, -0.5, 0], increments: 5}
    expect:
      - {check: converged}
      - {check: position, node: crown, axis: x, value: 4.0, tol: 1.0e-6}
      - {check: position, node: crown, axis: y, value: 4.0, tol: 1.0e-6}
      - {check: position, node: crown, axis: z, min: 1.0}
      - {check: max_utilisation, max: 1.0}

  - name: brace
    description: Diagonal steel ties across every cell at their erected length (the Multihalle's cable bracing) lock the lattice's shear.
    actions:
      - {action: cable, name: diagonals, material: steel, section: tie, a: [lattice_u0.0, lattice_u0.2, lattice_u0.4, lattice_u0.6, lattice_u1.0, lattice_u1.2, lattice_u1.4, lattice_u1.6, lattice_u2.0, lattice_u2.2, lattice_u2.4, lattice_u2.6, lattice_u3.0, lattice_u3.2, lattice_u3.4, lattice_u3.6, lattice_u0.2, lattice_u0.4, lattice_u0.6, lattice_u0.8, lattice_u1.2, lattice_u1.4, lattice_u1.6, lattice_u1.8, lattice_u2.2, lattice_u2.4, lattice_u2.6, lattice_u2.8, lattice_u3.2, lattice_u3.4, lattice_u3.6, lattice_u3.8], b: [lattice_u1.2, lattice_u1.4, lattice_u1.6, lattice_u1.8, lattice_u2.2, lattice_u2.4, lattice_u2.6, lattice_u2.8, lattice_u3.2, lattice_u3.4, lattice_u3.6, lattice_u3.8, lattice_u4.2, lattice_u4.4, lattice_u4.6, lattice_u4.8, lattice_u1.0, lattice_u1.2, lattice_u1.4, lattice_u1.6, lattice_u2.0, lattice_u2.2, lattice_u2.4, lattice_u2.6, lattice_u3.0, lattice_u3.2, lattice_u3.4, lattice_u3.6, lattice_u4.0, lattice_u4.2, lattice_u4.4, lattice_u4.6]}
    expect:
      - {check: converged}
      - {check: max_displacement, max: 1.0e-9}

  - name: self-weight
    actions:
      - {action: self_weight, g: [0, 0, -9.81]}
    expect:
      - {check: converged}
      - {check: reaction_sum, axis: z, value: 313.92, tol: 1.0e-4}
      - {check: position, node: crown, axis: x, value: 4.0, tol: 1.0e-6}
      - {check: position, node: crown, axis: y, value: 4.0, tol: 1.0e-6}
      - {check: max_utilisation, max: 1.0}
