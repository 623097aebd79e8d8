name: gridshell
description: A small flat lattice of bent strips, pinned at the corners, loaded by self-weight, then coupled rigidly at one crossing.
materials:
  timber: {E: 10.0e9, density: 500, strength: 40.0e6}
  steel: {E: 210.0e9, density: 7850}
sections:
  lath: {type: rectangle, b: 0.05, t: 0.02}
  rope: {type: area, A: 1.0e-5}
geometry:
  grids:
    - name: shell
      material: timber
      section: lath
      u: [3, 0, 0]
      v: [0, 3, 0]
      rods_u: 3
      rods_v: 3
      segments_between: 2
node_sets:
  corners:
    - {near: [0, 0, 0]}
    - {near: [3, 0, 0]}
    - {near: [0, 3, 0]}
    - {near: [3, 3, 0]}
stages:
  - name: pin-corners
    actions:
      - {action: pin, nodes: corners, name: corner-pins}
  - name: lift-centre
    actions:
      - {action: pin, nodes: {near: [1.5, 1.5, 0]}, axes: z, name: prop}
      - {action: move, nodes: {near: [1.5, 1.5, 0]}, by: [0, 0, 0.3], increments: 3}
  - name: tie-and-weight
    actions:
      - {action: cable, name: tie, a: shell_u0.start, b: shell_u2.end, material: steel, section: rope, contraction: 0.98, increments: 2}
      - {action: self_weight}
    expect:
      # the supports carry the whole weight: lattice 88.29 N plus the steel tie 3.20 N
      - {check: reaction_sum, axis: z, value: 91.4919, tol: 1.0e-3}
