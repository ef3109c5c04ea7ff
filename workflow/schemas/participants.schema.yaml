$schema: "https://json-schema.org/draft/2020-12/schema"
title: one row of logs/participants.tsv
description: >
  Tab-separated, one row per participant folder under logs/. Adding a
  participant = adding a folder logs/<participant>/ and a row here.
type: object
additionalProperties: false
required: [participant, task]
properties:
  participant:
    type: string
    pattern: "^[A-Za-z0-9][A-Za-z0-9_.-]*$"
    description: the folder name under logs/
  task:
    enum: [handover, pick-place]
    description: handover (the wrist is tracked) or pick-place (the cup is tracked)
  synthetic:
    enum: ["yes", "no"]
    default: "no"
    description: yes for the bundled virtual cohort; every output made from it says so
  notes:
    type: string
    description: free notes
