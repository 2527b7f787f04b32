# The full study of the thesis (Table 4.1): every map, 50 runs per (map, texture, spawn) row,
# all five architectures x classification and regression x 5 seeds.
#   snakemake -j2 results/report.html --configfile configs/thesis.yaml
# Data generation (simulate .. merge) fits a 2-core machine; the training matrix is a job for a
# GPU or a cluster (snakemake --profile profiles/slurm ...).
seed: 1
terrain: {size: 10.0, resolution: 0.02}
textures:
  rocks1: {height: 0.04, feature_sizes: [0.1, 0.2, 0.5]}
  rocks2: {height: 0.08, feature_sizes: [0.1, 0.2, 0.5]}
  rocks3: {height: 0.12, feature_sizes: [0.1, 0.2, 0.5]}
robot:
  name: krock
  body_length: 0.85
  sensor_to_head: 0.14
  torso_height: 0.16
  body_width: 0.16
  body_thickness: 0.05
  upper_leg: 0.18
  foot_radius: 0.02
  mass: 1.4
  motor_torque: 1.5
  motor_speed: 8.0
  foot_friction: 1.0
  gait: {frequency: 1.0, duty: 0.75, hip_swing: 0.8, lift: 0.5, knee_tuck: 0.6, spine_swing: 0.4, tail_swing: 0.2}
simulation: {timestep: 0.004, rate: 50, solver_iterations: 30, spawn_margin: 0.44}
calibration: {runs: 8, max_time: 10.0, size: 12.0}
threshold_calibration: {obstacle: bumps3, slope: slope_rocks1, obstacle_time: 20.0, slope_time: 10.0}
dataset: {dt: 2.0, threshold: 0.20, drop_first: 1.0, border: 0.44, val_fraction: 0.1}
training:
  architecture: microresnet-7x7-se
  epochs: 10
  batch_size: 128
  optimizer: adam
  learning_rate: 0.001
  weight_decay: 0.0001
  pct_start: 0.8
  precision: auto       # bfloat16 autocast where the CPU (AMX) or GPU has it
  compile: true         # torch.compile: ~20 s per job, then ~1.2x faster (needs a C++ compiler on CPU nodes)
  samples_per_epoch: null
  augment: {p_dropout: 0.8, p_noise: 0.7}
selection:
  seeds: [0, 1, 2, 3, 4]
  models:
    microresnet-7x7-se: [classification, regression]
    microresnet-7x7: [classification, regression]
    microresnet-3x3-se: [classification, regression]
    microresnet-3x3: [classification, regression]
    original: [classification, regression]
  baselines: [majority, hog_rf]
  baseline_samples: 50000
repeatability: {starts: [under_way, fresh], poses: 20, held_out_poses: 100, repeats: 4}
report: {interpret_sample: 2000, clusters: 50}
travmap: {maps: [quarry, bars1, arc_rocks, corridors1], headings: 4, stride: 5}
maps:
  bumps0: {kind: bumps, height: 0.08, role: train, runs: 50, max_time: 10, textures: [none, rocks1, rocks2], params: {feature_size: 1.2}}
  bumps1: {kind: bumps, height: 0.12, role: train, runs: 50, max_time: 10, textures: [none, rocks1, rocks2], params: {feature_size: 1.0}}
  bumps2: {kind: bumps, height: 0.18, role: train, runs: 50, max_time: 10, textures: [none, rocks1, rocks2], params: {feature_size: 0.9}}
  bumps3: {kind: bumps, height: 0.25, role: train, runs: 50, max_time: 10, textures: [none, rocks1, rocks2], params: {feature_size: 0.8}}
  steps1: {kind: steps, height: 0.20, role: train, runs: 50, max_time: 10, params: {feature_size: 3.0, levels: 3}}
  steps2: {kind: steps, height: 0.30, role: train, runs: 50, max_time: 10, spawns: [flat], params: {feature_size: 2.0, levels: 4}}
  steps3: {kind: steps, height: 0.40, role: train, runs: 50, max_time: 10, params: {feature_size: 1.5, levels: 5}}
  rails1: {kind: rails, height: 0.15, role: train, runs: 50, max_time: 20, spawns: [flat], params: {feature_size: 3.0, width: 0.08}}
  rails2: {kind: rails, height: 0.20, role: train, runs: 50, max_time: 10, spawns: [flat], params: {feature_size: 2.0, width: 0.12}}
  rails3: {kind: rails, height: 0.25, role: train, runs: 50, max_time: 10, spawns: [flat], params: {feature_size: 1.5, width: 0.2}}
  bars1: {kind: bars, height: 0.20, role: train, runs: 50, max_time: 10, spawns: [flat], params: {feature_size: 3.5, width: 0.1}}
  bars2: {kind: bars, height: 0.12, role: train, runs: 50, max_time: 10, spawns: [flat], params: {feature_size: 3.0, width: 0.2}}
  bars3: {kind: bars, height: 0.30, role: train, runs: 50, max_time: 10, spawns: [flat], params: {feature_size: 2.5, width: 0.05}}
  ramp0: {kind: ramp, height: 2.0, role: train, runs: 50, max_time: 10, textures: [rocks1, rocks2], params: {angle: 0.5, bumps: 0.05}}
  ramp1: {kind: slope, height: 1.2, role: train, runs: 50, max_time: 10, params: {feature_size: 5.0}}
  slope_rocks1: {kind: slope, height: 1.5, role: train, runs: 50, max_time: 10, textures: [rocks3], params: {feature_size: 4.0}}
  holes1: {kind: holes, height: 0.20, role: train, runs: 50, max_time: 10, params: {feature_size: 0.8, fill: 0.15}}
  # past the thesis: its model failed on corridors for lack of them
  corridors1: {kind: corridor, height: 0.3, role: train, runs: 50, max_time: 10, spawns: [flat], params: {widths: [0.3, 0.45, 0.6, 0.8, 1.0]}}
  corridors2: {kind: corridor, height: 0.2, role: train, runs: 50, max_time: 10, spawns: [flat], params: {widths: [0.35, 0.5, 0.7, 0.9]}}
  # past the thesis: the rocks of arc_rocks on flat ground, which no map of Table 4.1 has; without
  # them the model calls arc_rocks' traversable rock fields blocked (evaluation ROC AUC 0.49)
  boulders1: {kind: boulders, height: 0.10, role: train, runs: 50, max_time: 10, params: {rock_size: 0.2}}
  boulders2: {kind: boulders, height: 0.18, role: train, runs: 50, max_time: 10, params: {rock_size: 0.3}}
  # past the thesis: 5-octave fractal hills with the real DEM's slopes (as in config.yaml)
  hills1: {kind: slope, height: 0.5, role: train, runs: 50, max_time: 10, params: {feature_size: 3.0, octaves: 5}}
  # real elevation: 150 x 150 cells (1.5 x 1.5 km) of the USGS Jacksboro fault DEM, as 10 m x 0.5 m
  quarry: {kind: dem, height: 0.5, role: test, runs: 50, max_time: 20, params: {crop: [100, 250, 100, 250]}}
  arc_rocks: {kind: arc_rocks, height: 1.5, role: evaluation, runs: 50, max_time: 10, params: {rock_height: 0.1}}
