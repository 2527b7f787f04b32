# Default run, from scratch on 2 cores, before the four real training crops (160 runs): 25.0-25.2
# minutes where bfloat16 is native (AVX-512 BF16), 31.9 there with float32 forced; 28.0 on a
# plain CPU (float32). With them: 44.4 on a plain CPU that simulates 1.7 times as slowly as the
# 28.0-minute one, about 29 expected there; with 15 solver iterations 45.1 against 51.8 for 30 on
# plain EPYCs of about one speed; 38.3 with the report's figures faster on a plain EPYC that ran
# every rule 0.86 times as long (README, "The default run's time").
#   snakemake -j2 results/report.html
# Units: metres, seconds, radians. Validated against schemas/config.schema.yaml.
seed: 1

terrain:
  size: 10.0          # side of each square map (m)
  resolution: 0.02    # m/px: 10 m -> 500 x 500 px

# Rock textures added on top of a map (a map's textures list names them; "none" = the map itself)
textures:
  rocks1: {height: 0.04, feature_sizes: [0.1, 0.2, 0.5]}
  rocks2: {height: 0.08, feature_sizes: [0.1, 0.2, 0.5]}

# The robots, name -> description; each one's results sit under results/{name}/ (kinds:
# generated_legged, generated_wheeled, urdf; see the README and configs/robots.yaml).
# The Krock-like robot: the URDF is generated from this spec (results/krock/robot.urdf)
robots:
  krock:
    kind: generated_legged
    body_length: 0.85     # head tip to tail tip
    sensor_to_head: 0.14  # pose sensor (IMU) to head tip
    torso_height: 0.16    # pose sensor above flat ground while walking
    body_width: 0.16
    body_thickness: 0.05
    upper_leg: 0.18       # sideways reach of the sprawling upper leg
    foot_radius: 0.02
    mass: 1.4             # kg
    motor_torque: 1.5     # N m
    motor_speed: 8.0      # rad/s
    foot_friction: 1.0
    gait:                 # fixed open-loop forward gait, one leg after the other
      frequency: 1.0      # steps of each leg per second
      duty: 0.75
      hip_swing: 0.8
      lift: 0.5
      knee_tuck: 0.6
      spine_swing: 0.4
      tail_swing: 0.2

simulation:
  timestep: 0.004       # 250 Hz physics
  rate: 50              # poses recorded at 50 Hz
  # contact and motor solver passes a physics step. 15 gives the labels of 30 and 50 (shares
  # within each other's run-to-run spread on bumps, steps and the real DEM) at 0.80-0.83 of 30's
  # CPU time; 10 lowered every map's share (python benchmarks/solver_iterations.py; README)
  solver_iterations: 15
  spawn_margin: 0.44    # 22 px at 2 cm/px, as the thesis

calibration:            # flat-ground walk that sets the patch length ahead of the robot
  runs: 4
  max_time: 10.0
  size: 12.0
  patch_shift: 0.0      # the thesis's patch; 0.2 m forward moved no real map past the seed spread (README)

threshold_calibration:  # thesis 4.5: walk into the highest bump for 20 s, up the steepest slope
  obstacle: bumps2
  slope: slope1
  obstacle_time: 20.0
  slope_time: 10.0

dataset:
  dt: 2.0               # advancement window (s)
  threshold: 0.20       # traversable when advancement > threshold (m): the Krock-like kind's; see README for the others
  drop_first: 1.0       # spawn lag (s)
  border: 0.44          # a run ends when the footprint comes this close to the edge (m)
  val_fraction: 0.1     # share of the training runs held out for validation (whole runs)

training:               # the final model, and the settings shared by the selection below
  # the dense network at half its width (issue 23: valid convolutions, blind to a constant
  # height offset, one 5 px stride: a whole map per heading in one pass). On this default's
  # former data (issue 22, benchmarks/quality.py, 5 x 90,000 patches, one seed each): validation
  # ROC AUC 0.907 against 0.889 for microresnet-7x7-se and 0.883-0.886 for it at half width
  # (microresnet-7x7-se-w8), at 2.5 to 4 times microresnet-7x7-se's samples a second
  architecture: dense-microresnet-w8
  epochs: 5
  batch_size: 128
  optimizer: adam
  learning_rate: 0.001
  weight_decay: 0.0001
  pct_start: 0.3
  samples_per_epoch: 60000   # 300,000 patches in all: 295 s of the default run on a plain 2-core CPU; 5 x 90,000
                             # gave validation 0.862 against 0.864 (issue 22, one seed): not worth its time
  seed: 0
  augment:              # label-preserving augmentation (traversability/augment.py); null for none
    p_dropout: 0.8
    p_noise: 0.7
    p_mirror: 0.5       # left-right mirror about the heading: test ROC AUC 0.863 -> 0.877 over 3 seeds (issue 15)
    # an elevation map's own errors (issue 22): per-cell noise up to 5 cm, registration steps up
    # to 3 cm and inpainted gaps, each on a share of the patches (see README, Robust to real maps)
    p_map_noise: 0.3
    map_noise: [0.0, 0.05]
    p_map_step: 0.2
    p_map_gap: 0.2

# The model the user gets: training.architecture trained once on 5 x 90,000 patches and averaged
# over each patch and its left-right mirror (test-time augmentation); members > 1 averages that
# many seeds (training.seed, +1, ...). Issue 15, 3 seeds each (benchmarks/quality.py): 5 x 30,000
# gave test ROC AUC 0.870-0.888 alone, 0.884 as an ensemble of three; the same time spent on one
# model of 5 x 90,000 gives 0.887-0.905. The averaged model is a candidate of the selection below.
ensemble:
  members: 1
  mirror: true

# Model selection: the classifier with the best validation score (the final models, their
# ensemble and the models below) becomes results/{robot}/models/best.pt. The score (criterion)
# is the mean ROC AUC of the real-DEM maps kept for validation (role validation), which ranked
# training data as the real test map did where the generated maps' validation runs did not
# (issue 22: README, Real terrain for selection); `val` ranks by the whole val split, as a
# training ranks its epochs either way. The default run compares the
# CNN of Chavez-Garcia et al. on the matrix's small sample budget and the baselines; the full
# matrix of the thesis (every architecture x task x 5 seeds) is configs/thesis.yaml's: at this
# budget its ranking did not repeat from seed to seed.
selection:
  criterion: validation_maps
  seeds: [0]
  models:
    original: [classification]
  baselines: [majority, hog_rf]
  baseline_samples: 20000
  epochs: 3                 # the matrix trains on a sample: 3 x 6,000 patches per model
  samples_per_epoch: 6000

# rounds of informative spawns (traversability/active.py): round r trains a small model on the
# rows of the rounds before it, runs it over every train map and spawns `runs` runs per map and
# texture where it is least certain (rows "round{r}", training only). Off by default: measured
# against the config's spawns at the same simulated time in README, Active rounds
active:
  rounds: 0
  runs: 10               # per train map and texture and round
  headings: 8            # of the round model's whole-map pass
  reach: 1.0             # a spawn scores the mean uncertainty of its first metre (m)
  spacing: 0.5           # between a round's spawns on a map (m)
  focus: 4.0             # drawn in proportion to score ** focus: twice as uncertain, 16 times as likely
  epochs: 3              # the round model's budget
  samples_per_epoch: 20000

# how repeatable the labels are: walks again from sampled validation / test / evaluation poses
# (traversability/repeatability.py), the ceiling that the simulator's spread puts on ROC AUC
repeatability:
  starts: [under_way]   # under_way: replay the pose's run to it, then branch; fresh: spawn anew behind it
  poses: 6              # per train map and texture, among its validation runs
  # per map and texture of role validation, test or evaluation: the real test map's ceiling
  # from 30 poses spans 0.89-0.99 (bootstrap 95 % interval), from 150 0.93-0.97 (issue 22)
  held_out_poses: 100
  repeats: 3            # walks from each pose
  jitter: 0.01          # noise in x and y (m): of the nudge under way, of the spawn when fresh
  yaw_jitter: 0.02      # noise in yaw (rad)

travmap:
  maps: [quarry, bars1, arc_rocks]
  headings: 4
  stride: 5             # px between evaluated positions (10 cm)
  paths:                # start and goal (x east, y north, m from the map centre) of the report's path;
    quarry: {start: [-4.0, 4.0], goal: [4.0, -4.0]}   # other maps: their largest region's far corners

# name: kind (see traversability/terrain/), height (m), role (train | test | evaluation),
#       runs per (texture, spawn) row, max_time (s), spawns, textures, params of the kind
maps:
  bumps1: {kind: bumps, height: 0.10, role: train, runs: 50, max_time: 10, params: {feature_size: 1.0}}
  bumps2: {kind: bumps, height: 0.25, role: train, runs: 50, max_time: 10, textures: [none, rocks1], params: {feature_size: 0.8}}
  bumps3: {kind: bumps, height: 0.18, role: train, runs: 50, max_time: 10, params: {feature_size: 1.5}}
  bars1: {kind: bars, height: 0.20, role: train, runs: 50, max_time: 10, spawns: [flat], params: {feature_size: 3.5, width: 0.1}}
  bars2: {kind: bars, height: 0.12, role: train, runs: 50, max_time: 10, params: {feature_size: 3.0, width: 0.2}}
  steps0: {kind: steps, height: 0.20, role: train, runs: 50, max_time: 10, params: {feature_size: 3.0, levels: 3}}
  steps1: {kind: steps, height: 0.30, role: train, runs: 50, max_time: 10, params: {feature_size: 2.0, levels: 4}}
  slope1: {kind: slope, height: 1.0, role: train, runs: 50, max_time: 10, textures: [rocks1], params: {feature_size: 4.0}}
  # gentle steps, smooth long slopes and fractal hills: what the real DEM looks like. Its nearest
  # neighbours in the features of a model trained on the thesis preset are steps (25 %) and ramps
  # (20 %); 5-octave hills of 0.5 m have its slopes (median 15 deg, 90th percentile 21-24 deg at 10 cm)
  ramp1: {kind: slope, height: 1.2, role: train, runs: 50, max_time: 10, params: {feature_size: 5.0}}
  hills1: {kind: slope, height: 0.5, role: train, runs: 50, max_time: 10, params: {feature_size: 3.0, octaves: 5}}
  holes1: {kind: holes, height: 0.20, role: train, runs: 50, max_time: 10, params: {feature_size: 0.8, fill: 0.15}}
  rails1: {kind: rails, height: 0.15, role: train, runs: 50, max_time: 10, spawns: [flat], params: {feature_size: 3.0, width: 0.1}}
  # past the thesis: arc_rocks' rock field on flat ground, so that the evaluation map's rocks are not unseen
  boulders1: {kind: boulders, height: 0.14, role: train, runs: 50, max_time: 10, params: {rock_size: 0.25}}
  # past the thesis (issue 22): the terrain the real world has, beside the simplex recipes. Eroded
  # fractal relief (droplet and thermal erosion: valleys, ridges, scree slopes), rock fields at
  # three scales, a quarry's benches, ditches, kerbs and stairs at the robot's step limit (it
  # climbs 8 cm and a 10 cm wall stops it), and a map of four recipes with parameters drawn from
  # ranges (domain randomisation). The obstacle maps spawn before an edge, facing it.
  eroded1: {kind: eroded, height: 0.5, role: train, runs: 50, max_time: 10, params: {feature_size: 4.0, octaves: 6}}
  eroded2: {kind: eroded, height: 0.9, role: train, runs: 40, max_time: 10, params: {feature_size: 6.0, octaves: 6, talus: 0.6}}
  scree1: {kind: scree, height: 0.3, role: train, runs: 40, max_time: 10, params: {sizes: [0.05, 0.15, 0.4], rock_heights: [0.02, 0.05, 0.12]}}
  terraces1: {kind: terraces, height: 0.08, role: train, runs: 40, max_time: 10, spawns: [edges], params: {bench: 1.0, face_angle: 1.2, edge_noise: 0.15}}
  ditches1: {kind: ditches, height: 0.12, role: train, runs: 40, max_time: 10, spawns: [edges], params: {width: 0.4, profile: V, rolling: 0.2}}
  kerbs1: {kind: kerbs, height: 0.08, role: train, runs: 40, max_time: 10, spawns: [edges], params: {feature_size: 3.0}}
  stairs1: {kind: stairs, height: 0.06, role: train, runs: 40, max_time: 10, spawns: [edges], params: {tread: 0.3, steps: 4, landing: 1.0}}
  mix1: {kind: composite, height: 0.3, role: train, runs: 50, max_time: 10, params: {cells: 2, recipes: {slope: {height: [0.3, 1.2], feature_size: [3, 6]}, scree: {height: [0.1, 0.3]}, terraces: {height: [0.04, 0.12], bench: [0.8, 1.5]}, stairs: {height: [0.04, 0.1]}}}}
  # real relief in training (issue 22: README, Real relief in training): four 100 x 100 cell crops
  # (1 x 1 km) of the same DEM as the quarry's (jb: Jacksboro), on none of the quarry's or the ridges' cells (the
  # DEM's west strip and its north edge), as 10 m x 0.5 m
  jb_w1: {kind: dem, height: 0.5, role: train, runs: 40, max_time: 10, params: {crop: [0, 100, 0, 100]}}
  jb_w2: {kind: dem, height: 0.5, role: train, runs: 40, max_time: 10, params: {crop: [100, 200, 0, 100]}}
  jb_w3: {kind: dem, height: 0.5, role: train, runs: 40, max_time: 10, params: {crop: [200, 300, 0, 100]}}
  jb_n1: {kind: dem, height: 0.5, role: train, runs: 40, max_time: 10, params: {crop: [0, 100, 150, 250]}}
  # real elevation: 150 x 150 cells (1.5 x 1.5 km) of the USGS Jacksboro fault DEM, as 10 m x 0.5 m
  quarry: {kind: dem, height: 0.5, role: test, runs: 40, max_time: 10, params: {crop: [100, 250, 100, 250]}}
  # real elevation kept for model selection (role validation: in the val split, never trained
  # on): two other 150 x 150 cell crops of the same DEM, beside the quarry's to its east, not on it,
  # so that selection ranks models as real terrain does (the generated maps' validation runs
  # did not: issue 22, edge spawns)
  ridges_ne: {kind: dem, height: 0.5, role: validation, runs: 30, max_time: 10, params: {crop: [0, 150, 253, 403]}}
  ridges_se: {kind: dem, height: 0.5, role: validation, runs: 30, max_time: 10, params: {crop: [194, 344, 253, 403]}}
  arc_rocks: {kind: arc_rocks, height: 1.5, role: evaluation, runs: 30, max_time: 10, params: {rock_height: 0.1}}
  # a synthetic evaluation map whose labels repeat (arc_rocks' do 76 % of the time: the
  # simulator's chaos on its rocks): eroded relief of another scale and seed than eroded1/2
  valleys: {kind: eroded, height: 0.7, role: evaluation, runs: 30, max_time: 10, params: {feature_size: 5.0, octaves: 5}}
