services: {dynamics: a, controller: b}
world: {obstacles: [{type: wall, from: [0, 0], to: [0, 0]}]}
