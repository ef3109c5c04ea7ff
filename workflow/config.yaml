# carefulness workflow configuration: the one place for split, gains, rates and
# thresholds. Validated against workflow/schemas/config.schema.yaml at start.
# Override any key on the command line, e.g. `--config logs=/data/my_lab_logs`.

# Input folder: <logs>/<participant>/<object>/<condition>/<trial>.{csv,c3d}
# plus <logs>/participants.tsv.
logs: logs
# Output folder.
results: results
# Make any rejected input file fatal (default: list it in
# results/ingest/rejected.tsv and go on with the other trials).
strict: false
# Master seed for everything random (model initialisation, synthetic cohort).
seed: 20201026

# Condition folder names (logs/<participant>/<object>/<condition>/...): the
# classifier label each carries and the cup's fill (fraction of its inner
# height, for the simulated liquid). A condition with label null is known but
# unlabelled: its trials are read and replayed, kept out of training and
# scoring, and listed as unlabelled (the paper's own recordings have "half").
# A folder name not in this table stops the workflow at start.
conditions:
  empty: {label: not_careful, fill: 0.0}
  full: {label: careful, fill: 0.9}
  half: {label: null, fill: 0.5}

# Per task: which rigid body (Motive) or marker (C3D) is tracked, and the
# target point that x is the distance to. target (the offline, hindsight
# analysis and the models' training data): "final" = the trial's own final
# (offset) position (handovers), or [x, y, z] in metres in the capture frame
# (pick and place: the place location). online_target: the causal replay's.
tasks:
  handover:
    body: wrist
    target: final
    # The causal replay's target, known before the motion: "participant" (the
    # mean main-stop point of the participant's other trials: a robot that has
    # watched a few handovers of this person), or [x, y, z] in metres in the
    # capture frame (a calibrated meeting point).
    online_target: participant
  pick-place:
    body: cup
    target: [0.45, 0.0, 0.78]
    online_target: [0.45, 0.0, 0.78]
# ROS 2 bags (rosbag2, MCAP or SQLite3) are read by content like the other
# formats: the tracked body is the /tf (or /tf_static) child frame named
# `body` (tf2_msgs/TFMessage), unless `ros_topic` names a topic of
# geometry_msgs/PoseStamped or TransformStamped messages, e.g.
#   handover: {body: wrist, target: final, ros_topic: /mocap/wrist/pose}

ingest:
  # Longest run of untracked frames that is interpolated [s]; longer = reject.
  max_gap_s: 0.25
  # Fewest valid samples that make a trial.
  min_samples: 24
  # Refuse files larger than this [MB] (no trial is anywhere near it).
  max_file_mb: 64
  # How the first column of a legacy frame,x,y,z file is read. "ticks": it
  # counts logger ticks, and the rows that carry a position are consecutive
  # 120 Hz capture samples (the paper's own recordings: most rows are empty and
  # the ticks between tracked rows are irregular, while the displacement from
  # one tracked row to the next is one capture frame's). "capture": it counts
  # capture frames (t = frame / 120 Hz; empty rows are untracked frames), for
  # labs whose frame column is the capture clock. Each trial's metadata says
  # how its clock was obtained.
  legacy_frame_column: ticks
  # Plausibility: what a human arm in a capture volume can do. A file outside
  # these limits is rejected, with its line, the value and the limit (a
  # constant offset, or a length unit or frame rate the file does not state,
  # scales every sample and lands far outside them).
  # Every tracked coordinate lies within +-this of the capture frame's
  # origin [m]. Lab capture volumes span a few metres (the demo cohort: at
  # most 1.3 m); a file in millimetres read as metres is 1000x off.
  max_abs_position_m: 20.0
  # Speed and acceleration are not judged sample by sample: a marker glitch
  # (real captures: single-frame jumps of 14 to 17 cm after a frozen marker;
  # the demo cohort: up to 40 cm) gives one-frame speeds of tens of m/s and
  # accelerations of hundreds of m/s^2 (the demo cohort's worst: 8 m/s and
  # 250 m/s^2), and the kinematics stage repairs it. Both are finite
  # differences over plausibility_baseline_s [s] (not one frame, so the
  # capture noise, 0.25 mm, stays near 0.1 m/s^2 at any frame rate), and a
  # limit is broken only where more than half of a plausibility_window_s [s]
  # window exceeds it: a glitch touches about 2 baselines (0.1 s) of a 0.5 s
  # window, a wrong unit or rate the whole motion.
  plausibility_baseline_s: 0.05
  plausibility_window_s: 0.5
  # Sustained speed limit [m/s]: real handover wrists peak at 0.29 (full) and
  # 0.43 m/s (empty) in the median trial and at most a few m/s; the demo
  # cohort's highest 0.5 s median is 0.78 m/s. Centimetres read as metres move
  # 100x faster.
  max_speed_m_s: 10.0
  # Sustained acceleration limit [m/s^2]: real peak decelerations are about
  # 1 m/s^2, the demo cohort's highest 0.5 s median is 4.7 m/s^2; 50 m/s^2
  # held for a quarter of a second would take a hand from rest to 12 m/s. A
  # frame rate 10x too high multiplies accelerations by 100.
  max_accel_m_s2: 50.0

kinematics:
  # Output rate of results/trials.parquet [Hz].
  rate_hz: 120.0
  # A jump larger than this away from and back to the path within
  # glitch_frames frames is a marker glitch [m].
  glitch_jump_m: 0.05
  glitch_frames: 2
  # Samples equal to the previous one for this many frames or more are frozen
  # marker output, treated as untracked.
  frozen_frames: 6
  # Savitzky-Golay smoothing window [s] and polynomial order.
  savgol_window_s: 0.1
  savgol_order: 3
  # Motion segmentation: speed thresholds with hysteresis [m/s].
  onset_speed: 0.05
  offset_speed: 0.03
  # Shortest movement kept [s]; shorter ones are twitches.
  min_duration_s: 0.2
  # Movements in the same direction separated by a pause shorter than this
  # are one movement [s].
  merge_gap_s: 0.15
  # The reach: when the recording starts mid-movement (real recordings start
  # during the approach), that first movement; otherwise the earliest movement
  # whose path length is at least this fraction of the longest movement's. A
  # retraction after the handover is never taken for the reach, even a faster one.
  main_fraction: 0.5
  # Shortest path a reach covers [m]. A recording whose tracked point never
  # covers it is near-static (a wrist that never moves) and is rejected.
  min_reach_m: 0.02
  # A movement that turns back by more than 90 degrees without stopping (the
  # retraction straight after the handover) is cut at the turn; the turn is
  # judged on the path this long before and after it [s].
  reversal_window_s: 0.1
  # The causal stream (what a robot watching the motion knows at each step): a
  # least-squares polynomial of this order over the last causal_window_s of
  # accepted samples, evaluated at the newest one. Unbiased (no lag) for motion
  # of that order within the window; noisier than the centred offline filter.
  causal_window_s: 0.1
  causal_order: 2

# The paper's split: which trials train the models; every other trial is the
# test set. Default: the paper's: 3 participants with the red cup.
split:
  train:
    participants: [p01, p02, p03]
    objects: [red-cup]

models:
  # SEDS models: every subsample-th sample of each trial (120 Hz samples are
  # strongly correlated within the 0.1 s smoothing window; 20 Hz keeps the
  # shape of a 0.5 s approach and makes the model selection's fits six times cheaper).
  subsample: 6

classifier:
  # Paper Eq. 3 and LLR step [s] (the capture period).
  dt: 0.008333333333333333
  # Sequential likelihood ratio: the correlation time [s] of successive
  # samples used to down-weight them (the smoothing window).
  llr_correlation_time_s: 0.1

# Every classifier and model setting is SELECTED inside the workflow, per fold,
# by leave-one-participant-out over that fold's training participants only:
# these are the grids. SEDS objective and K by the held-out conditional
# log-density; then, with those inner models, the rest by the inner folds'
# causal predictions: eps, the baselines' and the transfer classifier's
# regularisation and the calibration by the balanced accuracy at the end of
# the motion, the commitment thresholds (on the probability of the leading
# label) by the balanced share decided and right. Ties: the first value listed.
# The chosen values: results/folds/<fold>/selection.json (report/hyperparameters.csv).
selection:
  # SEDS objective: the likelihood gives the densities the likelihood-ratio
  # classifier needs; add mse to the list to have it compared (by the same
  # held-out log-density, it loses: its densities are fitted after the fact).
  objective: [likelihood]
  n_components: [2, 4, 6]
  eps: [0.4, 1.2, 4.0, 12.0, 40.0]
  paper_commit: [0.55, 0.6, 0.7, 0.8, 0.9]
  llr_commit: [0.8, 0.9, 0.95, 0.99]
  baseline_C: [0.1, 1.0, 10.0]
  baseline_commit: [0.6, 0.7, 0.8, 0.9]
  transfer_C: [0.01, 0.1, 1.0]
  transfer_calibration: [none, participant]
  transfer_commit: [0.6, 0.7, 0.8, 0.9]

evaluation:
  # Beside the paper's split: leave-one-participant-out, every trial predicted
  # by models and classifiers that never saw its participant (one fold per
  # participant of the pool, trained on the others; pool, trained on the
  # whole pool, for the participants outside it, e.g. pick and place).
  lopo: true
  # Tasks whose participants make the leave-one-participant-out pool.
  lopo_train_tasks: [handover]
  # "Early": correct and decided within this time of the recording's start [s].
  early_s: 0.5
  # Bootstrap resamples of the 95 % intervals (participants, then trials).
  bootstrap: 1000

# The simulated KUKA iiwa 14 that handles the cup after each trial.
robot:
  # Whose causal decision (paper's fold) picks the robot's mode: paper, llr,
  # baseline, transfer, majority, elapsed_threshold or peak_speed_threshold.
  # The robot starts when the decision is announced; an undecided classifier
  # leaves the robot careful, starting when the motion ends.
  classifier: paper
  # The person's final point maps into the robot's pick region on the table:
  # mocap_origin[task] (capture frame, m) lands on pick_center (robot frame,
  # m); offsets carry over one to one, clipped to +-pick_half_extent (the
  # region where the grasp is tested reliable: a 3x3 grid over +-5 cm).
  mocap_origin:
    handover: [0.24, -0.25]
    pick-place: [0.45, 0.0]
  pick_center: [0.8, -0.15]
  pick_half_extent: [0.05, 0.05]
  # Place location on the shelf (robot frame, m).
  place: [0.8, 0.3]
  # Physics step [s]: MuJoCo steps every 2.5 ms. MuJoCo keeps every
  # contact's time constant at least twice the step, so the finger pads' and
  # the liquid's 4 ms act as 5 ms (the liquid's spill tilts are unchanged).
  timestep: 0.0025
  # Control period [s]: the QP controller computes the torques every 5 ms
  # (200 Hz; KUKA's FRI torque overlay runs at 1 to 5 ms) and they are held
  # between; a whole number of timesteps.
  # The demo cohort's outcome table with 1 ms steps and a QP every step
  # agrees with this one within `carefulness bench outcomes`' tolerances (no
  # spill or placement changed, peak tilts within 0.33 degrees, cups within
  # 1 mm; mean completion per condition and mode within 0.05 s) for 2.2
  # times the robot jobs' time; with 4 ms steps it does not (peak tilts
  # beyond 0.5 degrees in 5 % of the trials, measured with the grasp at
  # 0.075).
  control_period: 0.005
  # Sampling period of the robot's track in the recordings and of the
  # outcomes' peak tilt, acceleration and furniture contact [s]: a whole
  # number of timesteps.
  record_period: 0.02
  # The two handling modes (robot/modes.py), picked by the classifier's label.
  # careful holds the gripper upright (the full 6-D pose task) with lower
  # gains and slower motions; not_careful tracks the position only, faster.
  # Gains: kp_* [1/s^2], kd_* [1/s] (null: critically damped, 2 sqrt(kp)), for
  # the tool position (pos), tool orientation (rot) and joint posture
  # (posture). Weights (w_*) of the QP objective, dimensionless: on the
  # squared acceleration errors of the position [m/s^2], orientation
  # [rad/s^2] and posture [rad/s^2] tasks, and on the squared torques [N m].
  # Where the orientation is free (not_careful, hold_orientation false, while
  # transporting), the rotation rows only damp the tool's angular velocity,
  # with gain kd_rot_free [1/s] and weight w_rot_free (0 disables them).
  # duration_scale [1] multiplies every move's duration.
  modes:
    careful:
      hold_orientation: true
      kp_pos: 100.0
      kd_pos: null
      kp_rot: 100.0
      kd_rot: null
      w_pos: 1.0
      w_rot: 1.0
      w_posture: 1.0e-3
      kp_posture: 10.0
      kd_posture: null
      w_tau: 1.0e-7
      duration_scale: 1.4
      w_rot_free: 0.0
      kd_rot_free: 0.0
    not_careful:
      hold_orientation: false
      kp_pos: 400.0
      kd_pos: null
      kp_rot: 100.0
      kd_rot: null
      w_pos: 1.0
      w_rot: 1.0
      w_posture: 1.0e-3
      kp_posture: 10.0
      kd_posture: null
      w_tau: 1.0e-7
      duration_scale: 1.0
      w_rot_free: 0.05
      kd_rot_free: 10.0
  # Timing and geometry of the pick and place (robot/trajectory.py). A move's
  # duration is max(min_duration, length / mean_speed) times the mode's
  # duration_scale (the move in around the cup uses fine_speed).
  task:
    # Mean tool speed of a move [m/s].
    mean_speed: 0.5
    # Shortest move [s].
    min_duration: 0.3
    # Pause while the gripper closes or opens [s].
    grip_time: 0.25
    # Grasp point above the cup's base [m]. In the side grasp the wrist is
    # level with it and the arm's collision cover reaches 6 cm below the
    # wrist: keep it above the table (robot_outcomes counts the trials in
    # which the robot touched the table or the shelf).
    grasp_height: 0.08
    # Stand-off behind the cup (along -x) before moving in, and after
    # releasing it [m].
    approach_offset: 0.14
    # Lifting height [m].
    lift: 0.10
    # Height above the place at which the gripper opens [m].
    place_clearance: 0.004
    # Pause above the place, tool held still in the grasp orientation, that
    # brings the cup upright before it is lowered [s].
    reorient_time: 0.4
    # Mean speed of the move in around the cup [m/s] (a fast move in lets the
    # closing fingers push the cup away).
    fine_speed: 0.25

# How each object (the <object> folder of logs/) is drawn in the recordings,
# at the simulated cup's pose: shape "cup" (a cylinder), "flute" (a bowl on
# a stem on a foot) or "mug" (a cylinder with a handle); colour RGBA 0-255
# (alpha < 255 is see-through, so the water shows); real dimensions in
# metres: radius (of the body or the bowl), height (overall), stem_height and
# foot_radius (flute), handle (how far a mug's handle sticks out). The
# simulated cup's physics is the same for every object.
objects:
  red-cup: {shape: cup, color: [205, 30, 35, 130], radius: 0.045, height: 0.12}
  plastic-cup: {shape: cup, color: [225, 230, 240, 110], radius: 0.036, height: 0.095}
  champagne: {shape: flute, color: [240, 225, 160, 100], radius: 0.034, height: 0.22, stem_height: 0.11, foot_radius: 0.035}
  blue-mug: {shape: mug, color: [35, 70, 200, 170], radius: 0.041, height: 0.095, handle: 0.03}
