$schema: "https://json-schema.org/draft/2020-12/schema"
title: carefulness workflow configuration
description: workflow/config.yaml; every split, gain, rate and threshold lives here.
type: object
additionalProperties: false
required: [logs, results, strict, seed, conditions, tasks, ingest, kinematics, split, models, classifier, selection, evaluation, robot]
definitions:
  positives:
    type: array
    minItems: 1
    uniqueItems: true
    items: {type: number, exclusiveMinimum: 0}
  commitments:
    description: commitment thresholds on the probability of the leading label
    type: array
    minItems: 1
    uniqueItems: true
    items: {type: number, minimum: 0.5, maximum: 1}
  point2:
    type: array
    items: {type: number}
    minItems: 2
    maxItems: 2
  point3:
    type: array
    items: {type: number}
    minItems: 3
    maxItems: 3
  object:
    type: object
    additionalProperties: false
    required: [shape, color, radius, height]
    properties:
      shape: {enum: [cup, flute, mug]}
      color:
        type: array
        items: {type: integer, minimum: 0, maximum: 255}
        minItems: 3
        maxItems: 4
      radius: {type: number, exclusiveMinimum: 0, maximum: 0.5, description: "outer radius of the body or bowl [m]"}
      height: {type: number, exclusiveMinimum: 0, maximum: 1.0, description: "overall height [m]"}
      stem_height: {type: number, exclusiveMinimum: 0, description: "flute: the bowl's bottom above the base [m]"}
      foot_radius: {type: number, exclusiveMinimum: 0, description: "flute: radius of the foot [m]"}
      handle: {type: number, minimum: 0, description: "mug: how far the handle sticks out [m]"}
  task:
    type: object
    additionalProperties: false
    required: [body, target, online_target]
    properties:
      body: {type: string, minLength: 1, description: "tracked rigid body (Motive), marker (C3D, legacy) or /tf child frame (ROS 2 bags) name"}
      ros_topic: {type: string, pattern: "^/", description: "ROS 2 bags: a geometry_msgs/PoseStamped or TransformStamped topic to read instead of the /tf child frame `body`"}
      target:
        description: '"final" (the trial''s own final point) or a fixed [x, y, z] in metres'
        oneOf:
          - {const: final}
          - {$ref: "#/definitions/point3"}
      online_target:
        description: '"participant" (the mean end point of the participant''s other trials) or a fixed [x, y, z] in metres'

        oneOf:
          - {const: participant}
          - {$ref: "#/definitions/point3"}
properties:
  objects:
    type: object
    description: how each object (logs/<participant>/<object>/...) is drawn in the recordings
    additionalProperties: {$ref: "#/definitions/object"}
  logs: {type: string, minLength: 1, description: input folder with participants.tsv}
  results: {type: string, minLength: 1, description: output folder}
  strict: {type: boolean}
  seed: {type: integer, minimum: 0}
  conditions:
    description: condition folder name -> its classifier label (null = known but unlabelled) and the cup's fill
    type: object
    minProperties: 1
    propertyNames: {pattern: "^[^/\\\\.][^/\\\\]*$"}
    additionalProperties:
      type: object
      additionalProperties: false
      required: [label, fill]
      properties:
        label: {enum: [careful, not_careful, null]}
        fill: {type: number, minimum: 0, maximum: 1}
  tasks:
    type: object
    additionalProperties: false
    required: [handover, pick-place]
    properties:
      handover: {$ref: "#/definitions/task"}
      pick-place: {$ref: "#/definitions/task"}
  ingest:
    type: object
    additionalProperties: false
    required: [max_gap_s, min_samples, max_file_mb, legacy_frame_column, max_abs_position_m,
               plausibility_baseline_s, plausibility_window_s, max_speed_m_s, max_accel_m_s2]
    properties:
      max_gap_s: {type: number, exclusiveMinimum: 0}
      min_samples: {type: integer, minimum: 2}
      max_file_mb: {type: number, exclusiveMinimum: 0}
      legacy_frame_column: {enum: [ticks, capture]}
      max_abs_position_m: {type: number, exclusiveMinimum: 0, description: "half-width of the capture volume [m]"}
      plausibility_baseline_s: {type: number, exclusiveMinimum: 0, description: "finite-difference baseline of speed and acceleration [s]"}
      plausibility_window_s: {type: number, exclusiveMinimum: 0, description: "window whose median must stay within the limits [s]"}
      max_speed_m_s: {type: number, exclusiveMinimum: 0, description: "sustained speed limit [m/s]"}
      max_accel_m_s2: {type: number, exclusiveMinimum: 0, description: "sustained acceleration limit [m/s^2]"}
  kinematics:
    type: object
    additionalProperties: false
    required: [rate_hz, glitch_jump_m, glitch_frames, frozen_frames, savgol_window_s, savgol_order, onset_speed, offset_speed, min_duration_s, merge_gap_s, main_fraction, min_reach_m, reversal_window_s, causal_window_s, causal_order]
    properties:
      rate_hz: {type: number, exclusiveMinimum: 0}
      glitch_jump_m: {type: number, exclusiveMinimum: 0}
      glitch_frames: {type: integer, minimum: 1, maximum: 10}
      frozen_frames: {type: integer, minimum: 2}
      savgol_window_s: {type: number, exclusiveMinimum: 0}
      savgol_order: {type: integer, minimum: 1, maximum: 5}
      onset_speed: {type: number, exclusiveMinimum: 0}
      offset_speed: {type: number, exclusiveMinimum: 0}
      min_duration_s: {type: number, minimum: 0}
      merge_gap_s: {type: number, minimum: 0}
      main_fraction: {type: number, exclusiveMinimum: 0, maximum: 1}
      min_reach_m: {type: number, minimum: 0}
      reversal_window_s: {type: number, exclusiveMinimum: 0}
      causal_window_s: {type: number, exclusiveMinimum: 0}
      causal_order: {type: integer, minimum: 1, maximum: 3}
  split:
    type: object
    additionalProperties: false
    required: [train]
    properties:
      train:
        type: object
        additionalProperties: false
        required: [participants, objects]
        properties:
          participants: {type: array, items: {type: string}, minItems: 1, uniqueItems: true}
          objects: {type: array, items: {type: string}, minItems: 1, uniqueItems: true}
  models:
    type: object
    additionalProperties: false
    required: [subsample]
    properties:
      subsample: {type: integer, minimum: 1, maximum: 60}
  classifier:
    type: object
    additionalProperties: false
    required: [dt, llr_correlation_time_s]
    properties:
      llr_correlation_time_s: {type: number, exclusiveMinimum: 0}
      dt: {type: number, exclusiveMinimum: 0}
  selection:
    type: object
    additionalProperties: false
    required: [objective, n_components, eps, paper_commit, llr_commit, baseline_C, baseline_commit, transfer_C,
               transfer_calibration, transfer_commit]
    properties:
      objective: {type: array, minItems: 1, uniqueItems: true, items: {enum: [likelihood, mse]}}
      n_components: {type: array, minItems: 1, uniqueItems: true, items: {type: integer, minimum: 1, maximum: 20}}
      eps: {$ref: "#/definitions/positives"}
      paper_commit: {$ref: "#/definitions/commitments"}
      llr_commit: {$ref: "#/definitions/commitments"}
      baseline_C: {$ref: "#/definitions/positives"}
      baseline_commit: {$ref: "#/definitions/commitments"}
      transfer_C: {$ref: "#/definitions/positives"}
      transfer_calibration: {type: array, minItems: 1, uniqueItems: true, items: {enum: [none, participant]}}
      transfer_commit: {$ref: "#/definitions/commitments"}
  evaluation:
    type: object
    additionalProperties: false
    required: [lopo, lopo_train_tasks, early_s, bootstrap]
    properties:
      lopo: {type: boolean}
      lopo_train_tasks: {type: array, minItems: 1, uniqueItems: true, items: {enum: [handover, pick-place]}}
      early_s: {type: number, exclusiveMinimum: 0}
      bootstrap: {type: integer, minimum: 100}
  robot:
    type: object
    additionalProperties: false
    required: [classifier, mocap_origin, pick_center, pick_half_extent, place, timestep, control_period, record_period, modes, task]
    properties:
      classifier: {enum: [paper, llr, baseline, transfer, majority, elapsed_threshold, peak_speed_threshold]}
      mocap_origin:
        type: object
        additionalProperties: false
        required: [handover, pick-place]
        properties:
          handover: {$ref: "#/definitions/point2"}
          pick-place: {$ref: "#/definitions/point2"}
      pick_center: {$ref: "#/definitions/point2"}
      pick_half_extent: {$ref: "#/definitions/point2"}
      place: {$ref: "#/definitions/point2"}
      timestep: {type: number, exclusiveMinimum: 0, maximum: 0.01}
      control_period: {type: number, exclusiveMinimum: 0, maximum: 0.01}
      record_period: {type: number, exclusiveMinimum: 0}
      modes:
        description: the handling modes (robot/modes.py ModeParams), by the classifier's labels
        type: object
        additionalProperties: false
        required: [careful, not_careful]
        $defs:
          gain: {type: number, minimum: 0, description: "kp [1/s^2] or kd [1/s]"}
          damping: {type: [number, "null"], minimum: 0, description: "kd [1/s]; null: critically damped, 2 sqrt(kp)"}
          weight: {type: number, minimum: 0, description: objective weight, dimensionless}
          mode:
            type: object
            additionalProperties: false
            required: [hold_orientation, kp_pos, kd_pos, kp_rot, kd_rot, w_pos, w_rot, w_posture, kp_posture,
                       kd_posture, w_tau, duration_scale, w_rot_free, kd_rot_free]
            properties:
              hold_orientation: {type: boolean, description: track the tool's orientation all the way}
              kp_pos: {$ref: "#/properties/robot/properties/modes/$defs/gain"}
              kd_pos: {$ref: "#/properties/robot/properties/modes/$defs/damping"}
              kp_rot: {$ref: "#/properties/robot/properties/modes/$defs/gain"}
              kd_rot: {$ref: "#/properties/robot/properties/modes/$defs/damping"}
              w_pos: {$ref: "#/properties/robot/properties/modes/$defs/weight"}
              w_rot: {$ref: "#/properties/robot/properties/modes/$defs/weight"}
              w_posture: {$ref: "#/properties/robot/properties/modes/$defs/weight"}
              kp_posture: {$ref: "#/properties/robot/properties/modes/$defs/gain"}
              kd_posture: {$ref: "#/properties/robot/properties/modes/$defs/damping"}
              w_tau: {$ref: "#/properties/robot/properties/modes/$defs/weight"}
              duration_scale: {type: number, exclusiveMinimum: 0, description: multiplies every move's duration}
              w_rot_free: {$ref: "#/properties/robot/properties/modes/$defs/weight"}
              kd_rot_free: {$ref: "#/properties/robot/properties/modes/$defs/gain"}
        properties:
          careful: {$ref: "#/properties/robot/properties/modes/$defs/mode"}
          not_careful: {$ref: "#/properties/robot/properties/modes/$defs/mode"}
      task:
        description: timing and geometry of the pick and place (robot/trajectory.py TaskParams)
        type: object
        additionalProperties: false
        required: [mean_speed, min_duration, grip_time, grasp_height, approach_offset, lift, place_clearance,
                   reorient_time, fine_speed]
        properties:
          mean_speed: {type: number, exclusiveMinimum: 0, description: "mean tool speed of a move [m/s]"}
          min_duration: {type: number, minimum: 0, description: "shortest move [s]"}
          grip_time: {type: number, minimum: 0, description: "gripper closing / opening pause [s]"}
          grasp_height: {type: number, minimum: 0, description: "grasp point above the cup's base [m]"}
          approach_offset: {type: number, minimum: 0, description: "stand-off behind the cup [m]"}
          lift: {type: number, minimum: 0, description: "lifting height [m]"}
          place_clearance: {type: number, minimum: 0, description: "release height above the place [m]"}
          reorient_time: {type: number, minimum: 0, description: "pause above the place [s]"}
          fine_speed: {type: number, exclusiveMinimum: 0, description: "mean speed of the move in [m/s]"}
