$schema: "https://json-schema.org/draft/2020-12/schema"
description: Configuration of the traversability pipeline (units - metres, seconds, radians)
type: object
required: [seed, terrain, simulation, calibration, dataset, training, selection, travmap, maps, threshold_calibration]
additionalProperties: false
properties:
  seed: {type: integer, minimum: 0, description: base seed; every job derives its own from it}
  terrain:
    type: object
    additionalProperties: false
    required: [size, resolution]
    properties:
      size: {type: number, exclusiveMinimum: 0, description: side of a square map (m)}
      resolution: {type: number, exclusiveMinimum: 0, description: metres per pixel}
  textures:
    type: object
    default: {}
    propertyNames: {pattern: "^[A-Za-z0-9_]+$"}
    additionalProperties:
      type: object
      additionalProperties: false
      required: [height]
      properties:
        height: {type: number, minimum: 0, description: rock height peak to peak (m)}
        feature_sizes: {type: array, items: {type: number, exclusiveMinimum: 0}, minItems: 1}
  robots:
    type: object
    minProperties: 1
    description: "name -> robot description; each kind's keys are checked by traversability.robots.parse_robot"
    propertyNames: {pattern: "^[A-Za-z0-9_]+$"}
    additionalProperties:
      type: object
      properties:
        kind: {default: generated_legged, description: traversability.robots.KINDS}
        threshold: {type: number, exclusiveMinimum: 0, description: "label threshold (m); default by kind, see README"}
  robot:
    type: object
    description: the old single robot, read as robots.NAME of kind generated_legged
    required: [name]
    additionalProperties: false
    properties:
      name: {type: string, pattern: "^[A-Za-z0-9_]+$"}
      body_length: {type: number, exclusiveMinimum: 0}
      sensor_to_head: {type: number, minimum: 0}
      torso_height: {type: number, exclusiveMinimum: 0}
      body_width: {type: number, exclusiveMinimum: 0}
      body_thickness: {type: number, exclusiveMinimum: 0}
      upper_leg: {type: number, exclusiveMinimum: 0}
      foot_radius: {type: number, exclusiveMinimum: 0}
      mass: {type: number, exclusiveMinimum: 0}
      motor_torque: {type: number, exclusiveMinimum: 0}
      motor_speed: {type: number, exclusiveMinimum: 0}
      foot_friction: {type: number, minimum: 0}
      gait:
        type: object
        additionalProperties: false
        properties:
          frequency: {type: number, exclusiveMinimum: 0}
          duty: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
          hip_swing: {type: number}
          lift: {type: number}
          knee_tuck: {type: number}
          spine_swing: {type: number}
          tail_swing: {type: number}
  simulation:
    type: object
    additionalProperties: false
    properties:
      timestep: {type: number, exclusiveMinimum: 0, default: 0.004}
      rate: {type: number, exclusiveMinimum: 0, default: 50}
      solver_iterations: {type: integer, minimum: 1, default: 15}
      ground_friction: {type: number, minimum: 0, default: 1.0}
      settle_time: {type: number, minimum: 0, default: 0.3}
      spawn_margin: {type: number, minimum: 0, default: 0.44, description: spawns stay this far from the edge (m)}
  calibration:
    type: object
    additionalProperties: false
    required: [runs, max_time]
    properties:
      runs: {type: integer, minimum: 1}
      max_time: {type: number, exclusiveMinimum: 0}
      size: {type: number, exclusiveMinimum: 0, default: 12.0, description: side of the flat calibration map (m)}
      patch_shift: {type: number, default: 0.0, description: "moves the patch forward (m), its size kept: less of the footprint behind the pose sensor, more ground ahead"}
  threshold_calibration:
    type: object
    additionalProperties: false
    required: [obstacle, slope]
    description: the robot against the highest bump of one map and up the steepest slope of another (thesis 4.5)
    properties:
      obstacle: {type: string, description: map whose highest point the robot walks into}
      slope: {type: string, description: map whose steepest stretch the robot climbs}
      obstacle_time: {type: number, exclusiveMinimum: 0, default: 20.0}
      slope_time: {type: number, exclusiveMinimum: 0, default: 10.0}
      max_slope_degrees: {type: number, exclusiveMinimum: 0, maximum: 90, default: 15.0, description: the climb starts at the steepest stretch no steeper than this}
  dataset:
    type: object
    additionalProperties: false
    required: [dt, threshold]
    properties:
      dt: {type: number, exclusiveMinimum: 0, description: advancement time window (s)}
      threshold: {type: number, description: traversable when advancement > threshold (m)}
      drop_first: {type: number, minimum: 0, default: 1.0}
      border: {type: number, minimum: 0, default: 0.44, description: a run ends when its footprint comes this close to the edge (m)}
      val_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.1}
  training:
    type: object
    additionalProperties: false
    properties:
      architecture: {type: string, default: microresnet-7x7-se, description: "the final model's architecture, a name of models.ARCHITECTURES (enum filled in by config.validate_config)"}
      epochs: {type: integer, minimum: 1, default: 5}
      batch_size: {type: integer, minimum: 1, default: 128}
      optimizer: {enum: [adam, sgd], default: adam}
      learning_rate: {type: number, exclusiveMinimum: 0, default: 0.001}
      weight_decay: {type: number, minimum: 0, default: 0.0001}
      label_smoothing: {type: number, minimum: 0, exclusiveMaximum: 1}  # absent: none (training.DEFAULTS)
      label_margin: {type: number, minimum: 0}  # soft targets' logistic spread about the threshold (m); absent: hard labels
      pct_start: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.3}
      samples_per_epoch: {type: [integer, "null"], minimum: 1, default: null}
      patience: {type: [integer, "null"], minimum: 1, default: null}
      seed: {type: integer, minimum: 0, default: 0}
      precision: {enum: [auto, float32, bfloat16], default: auto, description: "bfloat16 mixed precision; auto - where the CPU (AMX, AVX512-BF16) or GPU has it natively"}
      compile: {type: boolean, default: false, description: "torch.compile the model (needs a C++ compiler on the CPU; tens of seconds per job, then ~1.25x faster)"}
      memory_format: {enum: [auto, channels_last, contiguous], default: auto, description: "the layout of the tensors in training; auto - channels-last in bfloat16 and on a GPU, in float32 on a CPU the architecture's faster one (traversability.training.memory_format)"}
      augment:
        type: [object, "null"]
        default: null
        description: label-preserving augmentation (traversability/augment.py); null for none
        additionalProperties: false
        properties:
          p_dropout: {type: number, minimum: 0, maximum: 1}
          dropout: {type: array, items: {type: number, minimum: 0, maximum: 1}, minItems: 2, maxItems: 2}
          coarse_dropout: {type: array, items: {type: number, minimum: 0, maximum: 1}, minItems: 2, maxItems: 2}
          coarse_cell: {type: array, items: {type: integer, minimum: 1}, minItems: 2, maxItems: 2}
          p_noise: {type: number, minimum: 0, maximum: 1}
          noise_traversable: {type: array, items: {type: number, minimum: 0}, minItems: 2, maxItems: 2}
          noise_blocked: {type: array, items: {type: number, minimum: 0}, minItems: 2, maxItems: 2}
          noise_images: {type: integer, minimum: 1}
          noise_feature_sizes: {type: array, items: {type: number, exclusiveMinimum: 0}, minItems: 2, maxItems: 2}
          p_mirror: {type: number, minimum: 0, maximum: 1, description: "share of patches mirrored left-right about the heading axis (label-preserving for a left-right symmetric robot); 0 by default"}
          p_map_noise: {type: number, minimum: 0, maximum: 1, description: "share of patches given an elevation map's per-cell noise, made relative to the noisy height under the sensor; 0 by default"}
          map_noise: {type: array, items: {type: number, minimum: 0}, minItems: 2, maxItems: 2, description: "range of the noise's standard deviation (m)"}
          map_noise_cell: {type: array, items: {type: integer, minimum: 1}, minItems: 2, maxItems: 2, description: "range of the side of the blocks of equal noise (px; 1: white noise)"}
          p_map_step: {type: number, minimum: 0, maximum: 1, description: "share of patches given a registration step along a random line; 0 by default"}
          map_step: {type: array, items: {type: number, minimum: 0}, minItems: 2, maxItems: 2, description: "range of the step's height (m), either sign"}
          p_map_gap: {type: number, minimum: 0, maximum: 1, description: "share of patches given gaps filled with the smoothed heights around them; 0 by default"}
          map_gap: {type: array, items: {type: number, minimum: 0, maximum: 1}, minItems: 2, maxItems: 2, description: "range of the share of the patch missing"}
          map_gap_cell: {type: array, items: {type: integer, minimum: 1}, minItems: 2, maxItems: 2, description: "range of the side of the missing blobs (px)"}
          map_gap_smoothing: {type: integer, minimum: 1, description: "side of the box filter whose heights fill a gap (px, odd)"}
  selection:
    type: object
    additionalProperties: false
    required: [models, seeds]
    description: the model-selection matrix; the classifier with the best validation score (criterion) becomes best.pt
    properties:
      models:
        type: object
        minProperties: 1
        propertyNames: {type: string, description: "architectures, names of models.ARCHITECTURES (enum filled in by config.validate_config)"}
        additionalProperties:
          type: array
          minItems: 1
          items: {enum: [classification, regression]}
      seeds: {type: array, items: {type: integer, minimum: 0}, minItems: 1}
      criterion: {enum: [val, validation_maps], default: val, description: "what ranks the candidates of rule select (a training ranks its epochs by the whole val split) - val: the ROC AUC of the whole val split; validation_maps: the mean ROC AUC of the maps of role validation (at least one)"}
      baselines: {type: array, items: {enum: [majority, hog_rf]}, default: [majority, hog_rf]}
      baseline_samples: {type: [integer, "null"], minimum: 1, default: 20000, description: training patches for HOG + RF}
      epochs: {type: [integer, "null"], minimum: 1, default: null, description: training budget of the matrix (default training.epochs)}
      samples_per_epoch: {type: [integer, "null"], minimum: 1, default: null, description: training budget of the matrix}
  ensemble:
    type: [object, "null"]
    default: null
    additionalProperties: false
    description: "the model the user gets: training.architecture trained with `members` seeds (training.seed, training.seed + 1, ...) and averaged; a candidate of the selection like every classifier; null - a single final model"
    properties:
      members: {type: integer, minimum: 1, maximum: 16, default: 3}
      mirror: {type: boolean, default: true, description: "also average each patch with its left-right mirror about the heading (test-time augmentation; for a left-right symmetric robot)"}
  robustness:
    type: [object, "null"]
    default: null
    description: overrides of the crafted-patch study (traversability/robustness.py DEFAULT_STUDY); a sweep set to null is skipped
  reference_runs:
    type: object
    default: {}
    description: "recorded runs of robots of robots: (name -> its runs and their fit; traversability/reference_runs.py, traversability/fit.py); empty - no fit"
    propertyNames: {pattern: "^[A-Za-z0-9_]+$"}
    additionalProperties:
      type: object
      additionalProperties: false
      required: [runs, fit]
      properties:
        runs:
          type: object
          minProperties: 1
          description: "map of maps: -> its recorded poses (t, x, y, z, roll, pitch, yaw in the map's world frame, or in a CRS: crs)"
          additionalProperties:
            type: object
            additionalProperties: false
            required: [poses]
            properties:
              poses:
                description: "CSV or Parquet (columns run, t, x, y, z, roll, pitch, yaw), a ROS 1 .bag or a ROS 2 bag (one run each); a path or a list"
                oneOf: [{type: string}, {type: array, items: {type: string}, minItems: 1}]
              topic: {type: string, description: "a bag's odometry or pose topic (default - its only one)"}
              row_period: {type: number, exclusiveMinimum: 0, description: "s of the robot's own time between rows, when the log's t is another clock's (a simulator slower than real time under a wall-clock logger); the runs are driven again by it, the label reads t; absent - t is the robot's time"}
              crs: {type: string, description: "x, y of the poses are in a CRS on a file map read from a GeoTIFF - map (its own CRS) or any CRS GDAL reads (EPSG:4326 longitude and latitude, EPSG:326NN); absent - the map's world frame"}
        label: {type: object, default: {}, description: "reference_runs.LabelRule's fields (Chavez-Garcia et al.'s rule by default: 75 rows, t in [2, 18] s, 0.10 m)"}
        fit:
          type: object
          additionalProperties: false
          required: [maps, parameters]
          properties:
            name: {type: string, pattern: "^[A-Za-z0-9_]+$", description: "the fitted robot's name (default - the robot's, _fitted)"}
            maps: {type: array, items: {type: string}, minItems: 1, uniqueItems: true, description: maps of runs the fit uses; the others are held out}
            parameters:
              type: object
              minProperties: 1
              description: "keys of the robot's entry to free (fit.FREE by kind) -> range and scale"
              additionalProperties:
                type: object
                additionalProperties: false
                required: [range]
                properties:
                  range: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
                  log: {type: boolean, default: false}
            rounds: {type: integer, minimum: 1, default: 8, description: CMA-ES generations}
            population: {type: integer, minimum: 2, default: 8, description: candidates per round (parallel jobs)}
            sigma: {type: number, exclusiveMinimum: 0, default: 0.25, description: "CMA-ES's first step, on the parameters scaled to [0, 1]"}
            seed: {type: integer, minimum: 0, default: 0}
            runs_per_map: {type: [integer, "null"], minimum: 1, default: 8, description: "recorded runs each candidate drives again per fit map (null - all)"}
            max_time: {type: [number, "null"], exclusiveMinimum: 0, default: 10.0, description: "seconds of each run a candidate drives (null - as recorded)"}
            evaluation_runs: {type: [integer, "null"], minimum: 1, default: null, description: "recorded runs per map driven before and after the fit, in full (null - all)"}
            weights:
              type: object
              default: {}
              additionalProperties: false
              description: "the weight of each term of a candidate's score (fit.WEIGHTS: 1, heading_change 0)"
              properties:
                advancement: {type: number, minimum: 0, description: "Wasserstein distance of the advancements over the label's window, over its threshold"}
                heading_change: {type: number, minimum: 0, description: "Wasserstein distance of the heading's turn over that window, over fit.HEADING_SCALE (0.1 rad)"}
                share: {type: number, minimum: 0, description: difference of the traversable shares}
                stall_rate: {type: number, minimum: 0, description: difference of the shares of runs that stalled}
                flip_rate: {type: number, minimum: 0, description: difference of the shares of runs that flipped}
  active:
    type: object
    default: {}
    additionalProperties: false
    description: "rounds of informative spawns (traversability/active.py): round r trains a small model on the rows of the rounds before and spawns where it is least certain"
    properties:
      rounds: {type: integer, minimum: 0, default: 0, description: rounds after the config's own spawns (0 - none)}
      runs: {type: integer, minimum: 1, default: 10, description: runs per train map and texture in each round}
      headings: {type: integer, minimum: 1, default: 8, description: headings at which the round's model is run over each map}
      reach: {type: number, minimum: 0, default: 1.0, description: a spawn's score is the mean uncertainty of the poses up to this far ahead (m)}
      spacing: {type: number, minimum: 0, default: 0.5, description: no two spawns of a round closer than this (m) while the map has room}
      focus: {type: number, minimum: 0, default: 4.0, description: "a spawn is drawn in proportion to its score to this power (1 - in proportion, 0 - uniform)"}
      epochs: {type: integer, minimum: 1, default: 3, description: the round model's epochs}
      samples_per_epoch: {type: integer, minimum: 1, default: 20000, description: the round model's patches per epoch}
  repeatability:
    type: object
    default: {}
    additionalProperties: false
    description: walks again from sampled validation, test and evaluation poses (traversability/repeatability.py)
    properties:
      starts:
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [under_way, fresh]}
        default: [under_way]
        description: under_way replays the pose's run to it and branches there; fresh spawns the robot anew behind the pose
      poses: {type: integer, minimum: 1, default: 8, description: poses per train map and texture among the validation runs}
      held_out_poses: {type: integer, minimum: 1, default: 30, description: poses per map and texture of role validation, test or evaluation}
      repeats: {type: integer, minimum: 2, default: 3, description: walks from each pose}
      jitter: {type: number, minimum: 0, default: 0.01, description: noise in x and y (m), of the nudge under way or of the spawn}
      yaw_jitter: {type: number, minimum: 0, default: 0.02, description: noise in yaw (rad)}
  report:
    type: object
    default: {}
    additionalProperties: false
    properties:
      interpret_sample: {type: integer, minimum: 10, default: 2000, description: patches per split for the feature space}
      clusters: {type: integer, minimum: 1, default: 50, description: K-Means clusters of the feature space}
  travmap:
    type: object
    additionalProperties: false
    required: [maps]
    properties:
      maps: {type: array, items: {type: string}}
      headings: {type: integer, minimum: 1, default: 4}
      stride: {type: integer, minimum: 1, default: 5, description: evaluate every stride-th pixel}
      free_headings: {type: integer, minimum: 1, default: 32, description: headings of the orientation-free map (their minimum)}
      free_stride: {type: integer, minimum: 1, default: 10, description: px between positions of the orientation-free map}
      precision: {enum: [auto, float32, bfloat16], default: auto, description: "inference precision; auto - bfloat16 where the CPU or GPU has it natively (probabilities within ~1e-2)"}
      compile: {type: boolean, default: false, description: "run the model compiled by torch.compile (5-40 s to compile, then 1.5 to 1.7 times as fast on a 2-core CPU; falls back to eager with a warning)"}
      paths:
        type: object
        default: {}
        description: "start and goal (x east, y north, metres from the map centre) of the path the report plans on a map of travmap.maps; maps not named here get the far corners of their largest connected region"
        additionalProperties:
          type: object
          additionalProperties: false
          required: [start, goal]
          properties:
            start: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
            goal: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
  maps:
    type: object
    minProperties: 1
    propertyNames: {pattern: "^[A-Za-z0-9_]+$"}
    additionalProperties:
      type: object
      additionalProperties: false
      required: [kind, height, role, runs, max_time]
      properties:
        kind: {type: string, description: "a recipe of terrain.RECIPES or a file kind, terrain.FILE_KINDS (enum filled in by config.validate_config)"}
        height: {type: number, description: height scale (m)}
        size: {type: number, exclusiveMinimum: 0, description: side of the map (m), default terrain.size}
        role: {enum: [train, validation, test, evaluation], description: "train: its runs are trained on, val_fraction of them held out for validation; validation: every run validates (model selection), never trained on; test / evaluation: held out, never trained on nor selected by"}
        runs: {type: integer, minimum: 1, description: simulations per (texture, spawn) row}
        max_time: {type: number, exclusiveMinimum: 0, description: seconds per run}
        spawns: {type: array, items: {enum: [random, flat, edges]}, minItems: 1, default: [random], description: "random: uniform; flat: flat ground spread by K-Means; edges: a short walk before an obstacle's edge, facing it"}
        textures: {type: array, items: {type: string}, minItems: 1, default: [none]}
        params: {type: object, default: {}, description: the recipe's own parameters (see traversability/terrain/; composite nests recipes with ranges)}
        path: {type: string, description: "heightmap file for kind 'file': a GeoTIFF DEM (projected CRS in metres, values in metres, nodata = holes; its pixel size from the file) or an 8/16-bit PNG / TIFF scaled by height, or .npy in metres; resampled to terrain.resolution (at most 10x either way)"}
        file_resolution: {type: number, exclusiveMinimum: 0, description: "m/px of a 'file' heightmap without a georeference (PNG, TIFF, .npy; default terrain.resolution); a GeoTIFF gives its own"}
