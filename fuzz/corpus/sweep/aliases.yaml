base: ../../fuzz/tiny_world.yaml
set: {'robots[name=r2].sensor': &lidar {rate: 10, range_max: 4}, 'robots[name=r3].sensor': *lidar}
axes: [{path: duration, values: [0.5, 1]}]
