$schema: "https://json-schema.org/draft/2020-12/schema"
title: carefulness workflow configuration
description: workflow/config.yaml; every split, gain, rate and threshold lives here.
type: object
additionalProperties: false
required: [logs, results, strict, seed, tasks, ingest, kinematics, split, models, classifier, robot]
definitions:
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
    required: [body, target]
    properties:
      body: {type: string, minLength: 1, description: "tracked rigid body (Motive), marker (C3D, legacy) or /tf child frame (ROS 2 bags) name"}
      ros_topic: {type: string, pattern: "^/", description: "ROS 2 bags: a geometry_msgs/PoseStamped or TransformStamped topic to read instead of the /tf child frame `body`"}
      target:
        description: '"final" (the trial''s own final point) or a fixed [x, y, z] in metres'
        oneOf:
          - {const: final}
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
    required: [max_gap_s, min_samples, max_file_mb]
    properties:
      max_gap_s: {type: number, exclusiveMinimum: 0}
      min_samples: {type: integer, minimum: 2}
      max_file_mb: {type: number, exclusiveMinimum: 0}
  kinematics:
    type: object
    additionalProperties: false
    required: [rate_hz, glitch_jump_m, glitch_frames, frozen_frames, savgol_window_s, savgol_order, onset_speed, offset_speed, min_duration_s, merge_gap_s, main_fraction]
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
    required: [n_components, max_components, objective]
    properties:
      n_components:
        oneOf:
          - {type: integer, minimum: 1, maximum: 20}
          - {const: bic}
      max_components: {type: integer, minimum: 1, maximum: 20}
      objective: {enum: [likelihood, mse]}
  classifier:
    type: object
    additionalProperties: false
    required: [eps, dt, llr_threshold, llr_correlation_time_s, baseline_C]
    properties:
      llr_correlation_time_s: {type: number, exclusiveMinimum: 0}
      baseline_C: {type: number, exclusiveMinimum: 0}
      eps: {type: number, exclusiveMinimum: 0}
      dt: {type: number, exclusiveMinimum: 0}
      llr_threshold: {type: number, exclusiveMinimum: 0}
  robot:
    type: object
    additionalProperties: false
    required: [classifier, mocap_origin, pick_center, pick_half_extent, place, record_every, modes, task]
    properties:
      classifier: {enum: [paper, llr, baseline]}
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
      record_every: {type: integer, minimum: 1}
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
