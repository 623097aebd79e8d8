# Lateral-torsional buckling of a cantilever strip (Prandtl 1899, Michell 1899):
# a birch plywood strip (L = 1 m, b = 50 mm, t = 4 mm) clamped at its root with
# its wide face vertical, so a vertical tip load bends it about its strong axis.
# Below the critical load it only bends in its stiff plane; above it, it
# buckles sideways, bending about its weak axis and twisting. Only a rod with a
# material frame (two bending stiffnesses and torsion) shows this: with the
# isotropic bending vector the strip would simply sag under its weak-axis EI.
#
# Closed form (reference.closed_form.lateral_torsional_cantilever): with
# E I1 = 2.667 N m2 (weak), E I2 = 416.7 N m2 (strong), G J = 0.6077 N m2,
# P_cr = 4.0126 sqrt(E I1 G J) / L^2 = 5.108 N with the strong axis rigid, and
# 5.1295 N with the strong-axis deflection before buckling (the exact
# bifurcation of the Kirchhoff rod, which the discrete rod converges to at
# second order: tests/physics/test_rods.py measures 4.9e-5 at 100 segments).
# Stage below-critical loads 0.9 P_cr: the tip moves down only (no sideways
# motion, the equilibrium is stable). Stage above-critical raises the load to
# 1.2 P_cr: the straight-in-plane equilibrium is unstable and the solver's
# stability check leaves it along the buckling mode, sideways. The runner says
# so: the stage is flagged as having snapped (its tip moves far beyond the
# linear response to the load change), which is what buckling is.
name: strip_buckling
description: Lateral-torsional buckling of a cantilever strip on edge under a tip load (Prandtl-Michell, P_cr = 5.13 N).

materials:
  birch: {E: 1.0e10, G: 6.0e8, density: 680, strength: 50.0e6}
sections:
  strip: {type: rectangle, b: 0.05, t: 0.004}

geometry:
  rods:
    - name: strip
      material: birch
      section: strip
      line: {start: [0, 0, 0], end: [1, 0, 0]}
      normal: [0, 1, 0]          # the wide face looks sideways: the strip stands on edge
      segments: 40
      rest: straight

solver:
  method: newton
  tol: 1.0e-10

recording:
  record_every: 0

stages:
  - name: clamp-root
    actions:
      - {action: clamp, nodes: strip.start}

  - name: below-critical
    description: 0.9 P_cr at the tip, downwards; the strip bends in its stiff plane only.
    actions:
      - {action: load, nodes: strip.end, force: [0, 0, -4.6166], name: tip}
    expect:
      - {check: converged}
      - {check: position, node: strip.end, axis: y, value: 0, tol: 1.0e-9}
      - {check: position, node: strip.end, axis: z, max: -0.0035, min: -0.0040}

  - name: above-critical
    description: 1.2 P_cr; the strip buckles sideways and twists.
    actions:
      - {action: load, nodes: strip.end, force: [0, 0, -6.1554], mode: set}
    expect:
      - {check: converged}
      - {check: max_displacement, min: 0.2}
