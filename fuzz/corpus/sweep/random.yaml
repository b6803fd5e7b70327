base: ../../fuzz/tiny_world.yaml
sampling: random
samples: 3
axes:
  - {name: gain, path: 'formation[0].controller.lambda', range: {from: 0.5, to: 2}}
  - {name: psi, path: ['robots[name=r2].place.psi', 'formation[follower=r2].desired.psi'], values: [pi/2, 2*pi/3]}
