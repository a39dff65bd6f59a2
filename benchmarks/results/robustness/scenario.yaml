# The base scenario of this robustness table. Each run takes it and sets, from its
# grid point (the run_id): push.enabled (true), push.magnitude, push.duration,
# push.direction_deg, push.start (push.start + phase x the gait period),
# reflex.enabled and reflex.strategy, and simulation.sim_time (sweep.after
# seconds past the push).
cpg:
  a: 50.0
  b: 50.0
  mu0: 1.0
  tau: 50.0
  duty_ratio: 0.5
  swing_time: 0.3
  coupling_trot:
  - [0.0, -1.0, 1.0, -1.0]
  - [-1.0, 0.0, -1.0, 1.0]
  - [1.0, -1.0, 0.0, -1.0]
  - [-1.0, 1.0, -1.0, 0.0]
  coupling_lambda: 4.0
  lm_rest_rate: 50.0
  initial_state: [0.02, -0.01, 0.016, -0.02, 0.004, 0.002, -0.006, 0.0]
gait:
  forward_speed: 0.25
  knee_amplitude: 0.35
  min_hip_amplitude: 0.174
robot:
  urdf: ''
  leg_collisions: true
  foot_mesh_resolution: 0.0
  payload_mass: 0.0
  payload_offset: [0.0, 0.0, 0.085]
  effort_scale: 1.0
ground:
  friction: 0.8
  slope_deg: 0.0
  roughness: 0.0
  tile_size: 0.2
  seed: 0
plant_config:
  time_step: 0.002
  use_sampled_output_ports: true
  penetration_allowance: 0.001
  stiction_tolerance: 0.0001
  contact_model: hydroelastic_with_fallback
  discrete_contact_approximation: sap
  sap_near_rigid_threshold: 1.0
  contact_surface_representation: polygon
  adjacent_bodies_collision_filters: true
simulator_config:
  integration_scheme: runge_kutta2
  max_step_size: 0.002
  accuracy: 0.0001
  use_error_control: false
  start_time: 0.0
  target_realtime_rate: 0.0
  publish_every_time_step: false
sensing:
  lateral_filter_cutoff_hz: 1.67
  lateral_filter_order: 2
  mode: onboard
  imu_rate: 500.0
  accel_noise: 0.04
  gyro_noise: 0.005
  accel_bias: 0.0
  latency: 0.005
  seed: 0
  encoder_resolution: 0.0003835
  linear_encoder_resolution: 1.0e-05
  attitude_gain: 0.2
  attitude_accel_gate: 0.8
  velocity_process_noise: 1.0
  velocity_measurement_noise: 0.05
  velocity_innovation_gate: 3.0
  contact_margin: 0.01
reflex:
  enabled: true
  strategy: brace
  trigger: strategy
  lm_drive: strategy
  paper_additions: []
  acc_threshold: 2.5
  min_active_time: 0.0
  slide_travel: 0.03
  com_height: 0.0
  paper:
    release: zero_crossing
    threshold: auto
    threshold_scale: 1.25
    threshold_window: 2.4
    stance: hold
    foothold: diagonal
    lead_screw_gain: 10.0
  fast:
    speed_threshold: 0.25
    raw_acc_threshold: 6.0
    raw_acc_time: 0.005
    release_speed: 0.25
    release_roll_deg: 4.0
    ground_tilt_time: 1.0
    refractory_time: 1.2
  widen:
    spread_speed: 4.0
    return_speed: 0.5
    fraction: 1.0
    lm_gain_boost: 5.0
  brace:
    yield_gain: 0.8
    hold_stance: true
    hold_all: false
    stiff_when_wide: true
    hold_reach: 1.0
    hold_time: 0.02
  crouch:
    depth: 0.1
    speed: 2.0
    rise_speed: 0.2
  amplitudes:
    adapt_hip: false
    max_knee_lift: 0.05
push:
  enabled: false
  magnitude: 220.0
  start: 2.5
  duration: 0.2
  direction_deg: 0.0
  body: torso
  point: cog
  height: 0.0
  offset: [0.0, 0.0, 0.0]
simulation:
  sim_time: 10.0
  controller_period: 0.002
  implementation: fused
  log_signals: cheap
  log_period: 0.005
  settle_time: 2.0
  fall_angle_deg: 60.0
  fall_torso_clearance: 0.005
  stop_on_fall: true
  fall_check_period: 0.01
  recovery_window: 1.2
  recovery_roll_deg: 3.0
  recovery_pitch_deg: 3.0
  stop_on_outcome: false
  outcome_check_period: 0.1
sweep:
  forces: [50.0, 79.0, 108.0, 137.0, 166.0, 195.0, 224.0, 253.0, 282.0, 311.0, 340.0]
  directions_deg: [0.0]
  phases: [0.0]
  durations: [0.2]
  reflex: [true, false]
  strategies: []
  replicas: 1
  replica_noise: 0.01
  after: 2.5
