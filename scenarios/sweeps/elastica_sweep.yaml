# A design sweep over the bundled elastica arch (scenarios/elastica.yaml): how far the
# right foot is pushed in, against the strip's thickness.  Run with
#   run-sweep scenarios/sweeps/elastica_sweep.yaml
# Each variant is the base scenario with --set overrides; the closed-form
# position check of the base holds only for its 0.5 m push, so `set:` keeps the
# equilibrium checks and drops it.  Thick strips pushed far exceed the
# plywood's strength: those variants fail their max_utilisation check by
# design and are recorded in the summary with the reason.
name: sweep_elastica
scenario: elastica.yaml
set:
  stages.1.expect: [{check: converged}, {check: reaction_sum, nodes: ends, axis: x, value: 0.0, tol: 1.0e-6}]
  stages.2.expect: [{check: converged}, {check: max_utilisation, max: 1.0}]
combine: grid
axes:
  stages.1.actions.1.by.0: {start: -0.2, stop: -0.8, num: 4}   # [m] the push of the right foot
  sections.strip.t: [0.003, 0.005, 0.008]                      # [m] strip thickness
chart: {metric: max_utilisation, x: stages.1.actions.1.by.0, series: sections.strip.t}
