base: ../../fuzz/tiny_world.yaml
sampling: random
samples: 1
axes:
  - {name: gain, path: 'formation[444444444444444444444444444444444444444444444444444444444444444444444444444444444444444444440].controller./lambda', range: {from: 0., to: 2}}
  - {nameÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿ: psi, path: ['robots[name=r2ÿÆ].place.psi', 'formation[follower=r1].desidescription: noired.psi'], values: [pi/2, 2*pi/3]}
