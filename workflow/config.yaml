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

# Per task: which rigid body (Motive) or marker (C3D) is tracked, and the
# target point that x is the distance to. target: "final" = the trial's own
# final (offset) position (handovers), or [x, y, z] in metres in the capture
# frame (pick and place: the place location).
tasks:
  handover:
    body: wrist
    target: final
  pick-place:
    body: cup
    target: [0.45, 0.0, 0.78]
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
  # The reach is the earliest movement whose path length is at least this
  # fraction of the longest movement's (a reach followed by a retraction of
  # the same length keeps the reach).
  main_fraction: 0.5

# Which trials train the models; every other trial is the test set.
# Default: the paper's: 3 participants with the red cup.
split:
  train:
    participants: [p01, p02, p03]
    objects: [red-cup]

models:
  # Number of Gaussian components per model, or "bic" to choose by BIC in
  # [1, max_components]. Chosen by leave-one-participant-out on the training
  # split (results/report/model_selection.csv): with the likelihood objective
  # the held-out velocity RMSE is lowest and the held-out conditional
  # log-density levels off at K = 4; the MSE objective fits f(x) as well but
  # gives far worse densities, which the likelihood-ratio classifier uses.
  n_components: 4
  max_components: 6
  # SEDS objective: "likelihood" or "mse".
  objective: likelihood

classifier:
  # Paper Eq. 3 adaptation rate and step [s].
  eps: 4.0
  dt: 0.008333333333333333
  # Sequential likelihood-ratio classifier: decision threshold on |log LR|
  # (4.6 = log 99: commit at P >= 0.99), and the correlation time [s] of
  # successive samples used to down-weight them (the smoothing window).
  llr_threshold: 4.6
  llr_correlation_time_s: 0.1
  # Prefix-feature logistic-regression baseline: inverse regularisation.
  baseline_C: 1.0

# The simulated KUKA iiwa 14 that handles the cup after each trial.
robot:
  # Whose decision picks the robot's mode: paper, llr or baseline.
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
  # Recording period of the robot's track, in 1 ms physics steps.
  record_every: 20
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
    # Grasp point above the cup's base [m].
    grasp_height: 0.055
    # Stand-off behind the cup (along -x) before moving in, and after
    # releasing it [m].
    approach_offset: 0.14
    # Lifting height [m].
    lift: 0.10
    # Height above the place at which the gripper opens [m].
    place_clearance: 0.004
    # Pause above the place, tool held still in the grasp orientation, that
    # brings the cup upright before it is lowered [s].
    reorient_time: 0.2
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
