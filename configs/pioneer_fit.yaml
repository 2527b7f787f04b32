# The generated Pioneer 3-AT fitted to Chavez-Garcia et al.'s Gazebo Pioneer: their logged runs
# (50 runs of 20 s per map) on five of their heightmaps, in ../shared/reference-runs/ (the
# workdir's sibling; see its README). The fit frees the contact friction, the wheels' motor
# force and speed and the mass, fits on three maps and holds two out:
#   snakemake -j2 results/fit/pioneer/summary.json --configfile configs/pioneer_fit.yaml
# The fit of all five is configs/pioneer_fit_all.yaml. The fitted robot is results/fit/pioneer/robot.yaml, a robots:
# entry: add it as a second config file to build the dataset and the estimator of it, e.g.
#   snakemake -j2 results/report.html --configfile configs/pioneer_fit.yaml results/fit/pioneer/robot.yaml
seed: 1

# their heightmaps at their own pixel (10 m / 513 px), as their Gazebo read them: resampled to 2 cm,
# the 8-bit heightmaps' level steps (3.9 mm) are smoothed, and the rock texture with them
terrain: {size: 10.0, resolution: 0.019493177}

robots:
  pioneer:
    kind: generated_wheeled
    # the Pioneer 3-AT of their Gazebo runs as their URDF describes it (romarcg/traversability_estimation,
    # code/simulation/src/simulate_traversability/description/urdf/pioneer3at.urdf.xacro), not the
    # real robot's spec sheet: wheels of 0.17 x 0.05 m (collision cylinders) on axles 0.269 m apart
    # and 0.394 m across, a 21 kg chassis whose inertia is a 0.41 x 0.245 x 0.155 m box's, 7.2 kg
    # of wheels and hubs, the skid-steer plugin's 200 N m a wheel
    length: 0.439               # wheelbase + a wheel's diameter
    width: 0.444                # over the wheels
    wheel_diameter: 0.17
    wheel_width: 0.05
    body_height: 0.155
    ground_clearance: 0.074     # the chassis 0.177 m above a base 0.026 m below the ground
    # only the wheels touch the ground: their shares on the obstacle maps come within 0.05 of the
    # recorded ones (README, Fitting the simulated robot; with the chassis colliding, as their
    # collision mesh or as this box, the simulated shares there fall up to 0.14 below)
    chassis_collides: false
    mass: 28.2
    wheel_force: 200.0
    speed: 0.15                 # m/s, as Chavez-Garcia et al. commanded theirs

reference_runs:
  # row_period: their logs hold a row every 0.01 s of their robot's (Gazebo's) time under
  # wall-clock stamps about 0.02 s apart (tests/test_reference_runs.py): runs driven by that clock
  pioneer:
    runs:
      bumps1: {poses: ../shared/reference-runs/chavez-garcia-pioneer/runs/bumps1.parquet, row_period: 0.01}
      holes2: {poses: ../shared/reference-runs/chavez-garcia-pioneer/runs/holes2.parquet, row_period: 0.01}
      rails2: {poses: ../shared/reference-runs/chavez-garcia-pioneer/runs/rails2.parquet, row_period: 0.01}
      slope_rocks2: {poses: ../shared/reference-runs/chavez-garcia-pioneer/runs/slope_rocks2.parquet, row_period: 0.01}
      steps2: {poses: ../shared/reference-runs/chavez-garcia-pioneer/runs/steps2.parquet, row_period: 0.01}
    label: {window_rows: 75, t_min: 2.0, t_max: 18.0, max_tilt: 2.0, threshold: 0.10}   # theirs
    fit:
      maps: [bumps1, holes2, rails2]     # slope_rocks2 and steps2 held out
      parameters:
        friction: {range: [0.3, 2.0], log: true}
        lateral_friction: {range: [0.02, 1.0], log: true}   # across the wheel: a tyre slides sideways
        wheel_force: {range: [5.0, 400.0], log: true}  # N m per wheel
        speed: {range: [0.04, 0.20]}                   # m/s at the rim
        mass: {range: [10.0, 60.0], log: true}         # kg
      rounds: 8
      population: 8
      seed: 0
      runs_per_map: 8
      max_time: 10.0

# their worlds' ODE step (max_step_size 0.01): 2.3 times as fast as 0.004 s, the shares alike
simulation: {timestep: 0.01, rate: 50, solver_iterations: 30, spawn_margin: 0.44}

calibration: {runs: 4, max_time: 10.0, size: 12.0}

threshold_calibration: {obstacle: bumps1, slope: slope_rocks2, obstacle_time: 20.0, slope_time: 10.0}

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

selection:
  seeds: [0]
  models:
    microresnet-7x7-se: [classification]
  baselines: [majority]
  baseline_samples: 5000
  epochs: 1
  samples_per_epoch: 2000

travmap: {maps: [steps2], headings: 4, stride: 10}

# their heightmaps: 513 x 513 px over 10 m, height = grey / 255 x 1.0 m
maps:
  bumps1: {kind: file, path: ../shared/reference-runs/chavez-garcia-pioneer/heightmaps/bumps1.png, height: 1.0, file_resolution: 0.019493177, role: train, runs: 30, max_time: 20}
  holes2: {kind: file, path: ../shared/reference-runs/chavez-garcia-pioneer/heightmaps/holes2.png, height: 1.0, file_resolution: 0.019493177, role: train, runs: 30, max_time: 20}
  rails2: {kind: file, path: ../shared/reference-runs/chavez-garcia-pioneer/heightmaps/rails2.png, height: 1.0, file_resolution: 0.019493177, role: train, runs: 30, max_time: 20}
  slope_rocks2: {kind: file, path: ../shared/reference-runs/chavez-garcia-pioneer/heightmaps/slope_rocks2.png, height: 1.0, file_resolution: 0.019493177, role: test, runs: 30, max_time: 20}
  steps2: {kind: file, path: ../shared/reference-runs/chavez-garcia-pioneer/heightmaps/steps2.png, height: 1.0, file_resolution: 0.019493177, role: test, runs: 30, max_time: 20}
