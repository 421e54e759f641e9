fml: 1
system: s
modes: [a]
include: [x.fml.yaml]
components: [{id: c, fualts: [f], tests: [{id: t, causes: [q]}]}]
