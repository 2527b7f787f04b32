# The whole DAG in a few minutes, for the tests: small maps, few short runs, one epoch.
seed: 7
terrain: {size: 5.0, resolution: 0.02}
textures:
  rocks1: {height: 0.04, feature_sizes: [0.1, 0.2]}
robot:
  name: krock
calibration: {runs: 1, max_time: 5.0, size: 6.0}
simulation: {}
dataset: {dt: 2.0, threshold: 0.20, val_fraction: 0.25}
threshold_calibration: {obstacle: bumps1, slope: quarry, obstacle_time: 6.0, slope_time: 4.0}
training: {epochs: 2, batch_size: 64, samples_per_epoch: 512}
ensemble: {members: 2, mirror: true}
selection:
  criterion: validation_maps
  seeds: [0]
  models: {microresnet-7x7-se: [classification, regression], original: [classification]}
  baselines: [majority, hog_rf]
  baseline_samples: 500
  epochs: 1
  samples_per_epoch: 256
repeatability: {starts: [under_way, fresh], poses: 2, held_out_poses: 2, repeats: 2}
report: {interpret_sample: 100, clusters: 5}
travmap: {maps: [bars1], headings: 4, stride: 10, free_headings: 8, paths: {bars1: {start: [-2.0, -2.0], goal: [2.0, 2.0]}}}
maps:
  bumps1: {kind: bumps, height: 0.15, role: train, runs: 4, max_time: 6.0, textures: [none, rocks1], params: {feature_size: 0.8}}
  bars1: {kind: bars, height: 0.25, role: train, runs: 4, max_time: 6.0, params: {feature_size: 1.5}}
  quarry: {kind: dem, height: 1.0, role: test, runs: 2, max_time: 6.0}
  ridges: {kind: dem, height: 0.5, role: validation, runs: 3, max_time: 6.0, params: {crop: [0, 150, 253, 403]}}
robustness:
  runs: 1
  wall_distance: {values: [0.2, 0.6]}
  wall_height: {values: [0.04, 0.3]}
  grid: {heights: [0.04, 0.3], distances: [0.2, 0.6]}
  corridor: {values: [1.0, 0.3]}
  ramp: {values: [0.05, 0.4]}
