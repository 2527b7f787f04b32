# Two robots on the same maps: the Krock-like legged robot of the thesis and a four-wheel
# skid-steer robot after Chavez-Garcia et al.'s Pioneer 3-AT (driven at a fixed 0.15 m/s).
# Sized to compare the two, not for the best model of either (about 30 runs per map):
#   snakemake -j2 results/report.html --configfile configs/robots.yaml
# Each robot's results sit under results/{robot}/; maps, textures and spawns are shared. The
# report gives a card per robot and compares them (patches, % traversable, ROC AUC, label
# repeatability, the test map's traversability side by side on one colour scale).
# A URDF of your own goes in as a third entry, e.g. pybullet_data's Husky:
#   husky:
#     kind: urdf
#     urdf: husky/husky.urdf          # absolute, relative to the workdir, or to pybullet_data
#     sensor_link: base_link
#     controller: {type: wheels, speed: 0.3, force: 30,
#                  joints: {front_left_wheel: 1, front_right_wheel: 1, rear_left_wheel: 1, rear_right_wheel: 1}}
seed: 1

terrain: {size: 10.0, resolution: 0.02}

textures:
  rocks1: {height: 0.04, feature_sizes: [0.1, 0.2, 0.5]}

robots:
  krock:
    kind: generated_legged      # the spec and gait of config.yaml (their defaults)
  pioneer:
    kind: generated_wheeled     # Pioneer 3-AT: 0.508 x 0.497 m, wheels of 0.215 m, 12 kg
    speed: 0.15                 # m/s, as Chavez-Garcia et al. drove it
    # threshold: by default 0.20 m x its advancement in dt / Krock's 0.625 m (0.096 m)

simulation:
  timestep: 0.004
  rate: 50
  solver_iterations: 30
  spawn_margin: 0.44

calibration: {runs: 4, max_time: 10.0, size: 12.0}

threshold_calibration: {obstacle: bumps2, slope: slope1, obstacle_time: 20.0, slope_time: 10.0}

dataset: {dt: 2.0, threshold: 0.20, drop_first: 1.0, border: 0.44, val_fraction: 0.15}

training:
  architecture: microresnet-7x7-se
  epochs: 4
  batch_size: 128
  optimizer: adam
  learning_rate: 0.001
  weight_decay: 0.0001
  pct_start: 0.3
  samples_per_epoch: 24000
  seed: 0
  augment: {p_dropout: 0.8, p_noise: 0.7, p_mirror: 0.5}

# a small matrix: the comparison is of robots, not of architectures
selection:
  seeds: [0]
  models:
    microresnet-7x7-se: [classification]
  baselines: [majority]
  baseline_samples: 5000
  epochs: 1
  samples_per_epoch: 2000

repeatability:
  starts: [under_way]
  poses: 6
  held_out_poses: 20
  repeats: 3
  jitter: 0.01
  yaw_jitter: 0.02

report: {interpret_sample: 500, clusters: 8}

robustness:             # a small crafted-terrain study: two values per sweep, one run each
  runs: 1
  wall_distance: {values: [0.2, 0.6]}
  wall_height: {values: [0.04, 0.3]}
  grid: {heights: [0.04, 0.3], distances: [0.2, 0.6]}
  corridor: {values: [1.0, 0.3]}
  ramp: {values: [0.05, 0.4]}

travmap:
  maps: [terraces, quarry]     # the first is drawn for each robot side by side
  headings: 4
  stride: 10
  paths:
    quarry: {start: [-4.0, 4.0], goal: [4.0, -4.0]}
    terraces: {start: [-4.0, 4.0], goal: [4.0, -4.0]}

# the maps of config.yaml a wheeled robot meets too (fewer runs): both robots drive on them all
maps:
  bumps1: {kind: bumps, height: 0.10, role: train, runs: 30, max_time: 10, params: {feature_size: 1.0}}
  bumps2: {kind: bumps, height: 0.25, role: train, runs: 30, max_time: 10, params: {feature_size: 0.8}}
  bars2: {kind: bars, height: 0.12, role: train, runs: 30, max_time: 10, params: {feature_size: 3.0, width: 0.2}}
  steps0: {kind: steps, height: 0.20, role: train, runs: 30, max_time: 10, params: {feature_size: 3.0, levels: 3}}
  slope1: {kind: slope, height: 1.0, role: train, runs: 30, max_time: 10, textures: [rocks1], params: {feature_size: 4.0}}
  hills1: {kind: slope, height: 0.5, role: train, runs: 30, max_time: 10, params: {feature_size: 3.0, octaves: 5}}
  holes1: {kind: holes, height: 0.20, role: train, runs: 30, max_time: 10, params: {feature_size: 0.8, fill: 0.15}}
  boulders1: {kind: boulders, height: 0.14, role: train, runs: 30, max_time: 10, params: {rock_size: 0.25}}
  quarry: {kind: dem, height: 0.5, role: test, runs: 30, max_time: 10, params: {crop: [100, 250, 100, 250]}}
  # a held-out map of terraces, 8 cm steps (0.16 m over 3 levels): at the limit of both robots
  # (Krock climbs 8 cm, the wheeled robot's chassis stops at 8 cm). The wheeled robot crosses
  # every slope of quarry, so quarry alone gives it no untraversable test patch (no test ROC AUC)
  terraces: {kind: steps, height: 0.16, role: test, runs: 30, max_time: 10, params: {feature_size: 2.0, levels: 3}}
