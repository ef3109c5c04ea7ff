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
  task:
    type: object
    additionalProperties: false
    required: [body, target]
    properties:
      body: {type: string, minLength: 1, description: tracked rigid body (Motive) or marker (C3D, legacy) name}
      target:
        description: '"final" (the trial''s own final point) or a fixed [x, y, z] in metres'
        oneOf:
          - {const: final}
          - {$ref: "#/definitions/point3"}
properties:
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
    required: [classifier, mocap_origin, pick_center, pick_half_extent, place, record_every]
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
