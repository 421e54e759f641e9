fml: 1
system: small
modes: [a, b]
variables: {v_m: {unit: m, min: 0, max: 10}}
components:
  - id: s
    ports: {out: [o]}
    faults: [{id: f, prior: 0.1}, g]
    anomalies:
      - {id: x, causes: [f, y], delay_s: [0, 1]}
      - {id: y, causes: [x, g]}
      - {id: z, gate: and, causes: [x, {ref: g, delay_s: [1, .inf], modes: [b]}]}
    outputs: [{port: o, causes: [z]}]
  - id: n
    ports: {in: [i]}
    tests:
      - {id: t, causes: [in.i], latching: true}
      - {id: ad, causes: [s.y], active: true, modes: [a]}
    effects: [{id: e, function: leaf, impact: degraded, causes: [in.i]}]
connections: [{from: s.o, to: n.i, modes: [a]}]
functions: [{id: root, any: [leaf, other]}, {id: leaf, implemented_by: [s]}, {id: other}]
impacts: [{faults: [s.f], functions: {lost: [leaf]}, restrict: {v_m: {max: 5}}, force_mode: b}]
refinements:
  - group: [s.f, s.g]
    procedures: [{id: p, enables: [n.ad], requires: {mode: [a], v_m: {min: 1}, at_waypoint_tag: ok}}]
recoveries: [{id: r, trigger: [s.g], result_mode: a, restores: [leaf], once: true}]
