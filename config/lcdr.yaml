# LCDR cable robot: the one configuration every process reads.
#
# Units are SI unless a key says otherwise (_ms, _hz, _us ...).
# Frame {O}: origin at the centre of the top plate, z up (docs/model.md §2).
# Frame {m}: the platform centre M, same orientation as {O} (the platform only translates).
#
# Geometry derived from Table 1 of the LCDR paper with the documented choices
# (docs/model.md §2):
#   vertex i at angle theta_i = 180, 300, 60 deg about z; e_i = (cos, sin, 0),
#   tangent tau_i = (-sin, cos, 0);
#   upper pair i: anchors r*e_i +- d*tau_i (z = 0), platform points c*e_i +- d*tau_i,
#     r = 0.365, c = 0.103, d = sqrt(0.107^2 - 0.103^2) = 0.0289827534923789 m
#     (each pair an exact parallelogram, |c'_i| = 0.107 m);
#   lower cable j: anchor R*e_j + (0, 0, -0.990), platform point c*e_j, R = 0.705.
# Numbering: cables 1,2 = pair of vertex 1 (+tau, -tau); 3,4 = vertex 2; 5,6 = vertex 3;
#   7,8,9 = lower cables of vertices 1,2,3. Winches: 1-3 upper drums (one pair each),
#   4-6 lower drums. Indices in this file (winch:) are 1-based like the paper.

robot:
  name: LCDR
  mass_kg: 2.0                              # platform plus tool (Table 1)
  inertia_kgm2: [5.0e-4, 20.0e-4, 8.0e-4]   # Ixx, Iyy, Izz about the centre of mass (Table 1)
  com_offset_m: [0.0, 0.0, 0.0]             # r_g: centre of mass relative to M, in {m}
  # How far the true centre of mass may be from com_offset_m (a tool, a cable clamp, wear) [choice].
  # The controller cannot set how a drum's two cables share its tension: the moment balance
  # does, so an unknown offset moves tension from one to the other (~6 N per 10 mm here). The
  # tension distribution, the planner's check and the stop law raise the pair cables' lower
  # bound by the most an offset within this radius can move (docs/model.md §9, "Pair margins"). 0: r_g exact.
  com_uncertainty_m: 0.01
  gravity_mps2: [0.0, 0.0, -9.81]

  # Each cable: its base anchor a_k (in {O}), its platform attachment point b_k
  # (relative to M, in {m}), and the winch that winds it. Enter a surveyed robot as measured:
  # a drum's cables need not form an exact parallelogram (docs/model.md §15). The drum pays out
  # one length s_w; cable k is s_w + delta_k long (delta = 0 for a winch's first cable), and the
  # platform takes the small rotation the unequal pair lengths impose. Optional per cable
  # other than a winch's first: length_offset_m, delta_k as surveyed (within +-0.02 m); absent,
  # delta_k makes the platform level at robot.level_position_m. Refused: a pair's anchors or
  # attachment points < 5 mm apart, crossing cables, a pair > 10 mm off a parallelogram, or a
  # rotation > 0.15 rad at the workspace box's corners (2 mm off: up to ~0.09 rad there).
  cables:
    - {name: upper_1a, winch: 1, anchor_m: [-0.365, -0.0289827534923789, 0.0],            attachment_m: [-0.103, -0.0289827534923789, 0.0]}
    - {name: upper_1b, winch: 1, anchor_m: [-0.365, 0.0289827534923789, 0.0],             attachment_m: [-0.103, 0.0289827534923789, 0.0]}
    - {name: upper_2a, winch: 2, anchor_m: [0.207599800796022, -0.301607895635131, 0.0],  attachment_m: [0.0765998007960223, -0.0747092398436077, 0.0]}
    - {name: upper_2b, winch: 2, anchor_m: [0.157400199203978, -0.33059064912751, 0.0],   attachment_m: [0.0264001992039777, -0.103691993335987, 0.0]}
    - {name: upper_3a, winch: 3, anchor_m: [0.157400199203978, 0.33059064912751, 0.0],    attachment_m: [0.0264001992039777, 0.103691993335987, 0.0]}
    - {name: upper_3b, winch: 3, anchor_m: [0.207599800796022, 0.301607895635131, 0.0],   attachment_m: [0.0765998007960223, 0.0747092398436077, 0.0]}
    - {name: lower_1,  winch: 4, anchor_m: [-0.705, 0.0, -0.99],                           attachment_m: [-0.103, 0.0, 0.0]}
    - {name: lower_2,  winch: 5, anchor_m: [0.3525, -0.610547909668029, -0.99],            attachment_m: [0.0515, -0.0892006165897972, 0.0]}
    - {name: lower_3,  winch: 6, anchor_m: [0.3525, 0.610547909668029, -0.99],             attachment_m: [0.0515, 0.0892006165897972, 0.0]}

  # Drums (Table 1 gives inertia and damping; radius and encoder are [choice]s).
  winches:
    - {name: upper_1, drum_radius_m: 0.02, drum_inertia_kgm2: 0.58e-4, drum_damping_nms: 0.01, encoder_counts_per_rev: 16384}
    - {name: upper_2, drum_radius_m: 0.02, drum_inertia_kgm2: 0.58e-4, drum_damping_nms: 0.01, encoder_counts_per_rev: 16384}
    - {name: upper_3, drum_radius_m: 0.02, drum_inertia_kgm2: 0.58e-4, drum_damping_nms: 0.01, encoder_counts_per_rev: 16384}
    - {name: lower_1, drum_radius_m: 0.02, drum_inertia_kgm2: 0.58e-4, drum_damping_nms: 0.01, encoder_counts_per_rev: 16384}
    - {name: lower_2, drum_radius_m: 0.02, drum_inertia_kgm2: 0.58e-4, drum_damping_nms: 0.01, encoder_counts_per_rev: 16384}
    - {name: lower_3, drum_radius_m: 0.02, drum_inertia_kgm2: 0.58e-4, drum_damping_nms: 0.01, encoder_counts_per_rev: 16384}
  # Optional per winch: length_offset_m, the winch's length reading minus its true cable length
  # (its encoder's zero error, within +-0.1 m), as lcdr-calibrate measures it; the estimator
  # subtracts it from every reading. Absent: 0.

  # Optional: where the platform is level when pairs are not exact parallelograms (see
  # robot.cables); absent, the centre of the workspace box (limits.workspace_*_m).
  # level_position_m: [0.0, 0.0, -0.475]

  # The three winches whose lengths give the closed-form forward kinematics
  # (trilateration, Eq. 10-11): the upper drums.
  fk_winches: [1, 2, 3]

  cable_axial_stiffness_n: 1.0e5      # EA; a cable of length L has stiffness EA/L [choice]
  cable_damping_ratio: 0.02           # fraction of critical damping [choice]

limits:
  t_min_n: 20.0                       # minimum cable tension (Table 1)
  t_max_n: 2000.0                     # maximum cable tension [choice]
  # Axis-aligned box the platform centre must stay in, in {O}.
  workspace_min_m: [-0.30, -0.30, -0.80]
  workspace_max_m: [0.30, 0.30, -0.15]
  max_speed_mps: 1.0                  # planner limit on path speed
  max_accel_mps2: 10.0                # planner limit on path acceleration
  tension_margin_n: 1.0               # planner: tensions must be feasible within [t_min + m, t_max - m]

control:
  # Eq. 19: a = Xdd_d + Kd*Ed + Kp*E + Ki*int(E). Triple pole at -omega, omega = 40 rad/s
  # (docs/model.md §6): Kd = 3*omega, Kp = 3*omega^2, Ki = omega^3, per axis x, y, z.
  kp: [4800.0, 4800.0, 4800.0]        # 1/s^2
  kd: [120.0, 120.0, 120.0]           # 1/s
  ki: [64000.0, 64000.0, 64000.0]     # 1/s^3
  integrator_limit_ms: 0.01           # |int(E) dt| clamp per axis [m s] (anti-windup backstop)
  # Riding through the estimator's gaps (docs/architecture.md, "Safety chain"): a sample whose
  # POSE_ESTIMATE is late (the next sample came first, or estimate_wait_ms of wall time passed)
  # is answered from the controller's own closed-form kinematics of that sample, bias-corrected
  # against the estimator (degraded, reported); after fallback_max_s of that, or when no
  # kinematics are possible and extrapolate_max_ms have passed, a fault stop brings the platform
  # to rest on a smooth path.
  estimate_wait_ms: 20.0              # lockstep keeps its determinism unless the host stalls this long
  fallback_max_s: 2.0                 # covers an estimator restart (back-off + start-up)
  extrapolate_max_ms: 20.0
  max_setpoint_jump_m: 0.01           # a resume never jumps: a new path must start at the setpoint
  # The actuator layer applies the command for sample k over step k+1 -> k+2 (libs/actuator):
  # the controller acts for the middle of that interval, 1.5 control periods after the sample
  # (feedback predicted, the trajectory sampled that much ahead). 0 = no compensation.
  actuation_delay_ms: 1.5
  # A first-order low-pass on the feedback Kd*Ed + Kp*E of Eq. 19 (not the integral, not the
  # reference's acceleration): the drums (a cable on a drum is a spring on an inertia) and the
  # platform's rotation about its centre of mass have modes at 70-85 Hz that the 3-DOF law
  # cannot see and must not drive. 30 Hz keeps the loop stable for any velocity-filter walk
  # from 0.5 to 100, at 2 ms of delay margin (docs/stability.md, "The feedback's low-pass"). 0 = off.
  feedback_lowpass_hz: 30.0

rates:
  control_rate_hz: 1000.0             # CABLE_STATE / CABLE_CMD rate
  physics_rate_hz: 10000.0            # simulator sub-step rate
  heartbeat_rate_hz: 10.0

# The actuator layer (libs/actuator), one contract for the simulator and the drive gateway.
# The command answering sample k applies from step k+1 (as a synchronous RPDO). No valid
# CABLE_CMD for watchdog_ms: the layer brakes the platform itself, tension-controlled (every
# cable >= t_min): the static-balance tensions at the measured position plus a critically
# damped return, at stop_bandwidth_radps, to where the braking began, its deceleration built
# up at stop_jerk_mps3 at most; never a brake lock of moving drums. Valid commands resume.
# After hold_grace_ms more the stop is latched: only a HOLD answering the current sample on
# time resumes (deploy/README.md, "What lcdr-launch does with the processes").
actuator:
  watchdog_ms: 5.0
  hold_grace_ms: 15.0
  stop_bandwidth_radps: 25.0
  stop_jerk_mps3: 1000.0              # 10 m/s^2 (limits.max_accel_mps2) within 10 ms

sim:
  cable_model: ideal                  # ideal (the paper's ADAMS set-up) or elastic (the physical robot)
  quantize_encoders: true             # encoder lengths in whole counts of robot.winches[*].encoder_counts_per_rev
  encoder_noise_counts: 0.0           # std dev of Gaussian encoder noise [counts]
  speed_noise_mps: 0.0                # std dev of the cable speed measurement
  tension_noise_n: 0.0                # std dev of the winch tension measurement
  seed: 1                             # noise seed: same seed and inputs, same run
  lockstep_timeout_ms: 1000.0         # lockstep: wait this long for step k's CABLE_CMD, then count a miss
  extra_delay_ms: 0.0                 # actuator delay beyond the chain's: a command applies this much later (whole control periods, <= 100)
  # The sim.* keys above shape the simulated robot only; so does this optional one:
  # encoder_zero_offset_m: [0, 0, 0, 0, 0, 0]   # per winch, every encoder reading shifted by this [m] (within +-0.1 m)
  # A faulty encoder on one winch (1..6), from sim time at_s [s] for duration_s (0: to the end):
  # stuck freezes its reading (its speed reads 0), jump offsets it by offset_m (non-zero, within
  # +-1 m; the simulated drive flags a jump it can see, FAULT_ENCODER). docs/architecture.md,
  # "Safety chain"; a scenario can carry the same map (encoder_fault:).
  # encoder_fault: {winch: 2, kind: stuck, at_s: 2.5, duration_s: 0}
  # encoder_fault: {winch: 5, kind: jump, at_s: 2.5, duration_s: 0, offset_m: 0.02}
  # A simulated robot that differs from its model (other mass, EA, anchors ...) is a whole config
  # of its own for the simulator: lcdr-sim --sim-config, lcdr-run --sim-config (README.md).

estimator:
  encoder_sigma_counts: 0.2887        # quantisation alone: 1/sqrt(12) count; raise with sim.encoder_noise_counts
  robust_loss_scale: 3.0              # Cauchy loss scale, in encoder sigmas
  max_iterations: 10                  # Ceres iterations per update
  fault_threshold_sigma: 40.0         # residual beyond this many sigmas: that winch is excluded (stuck/jumping encoder)
  # The velocity filter (Kalman: position, velocity, unexplained acceleration d) is driven by
  # the acceleration the measured winch tensions give the platform (W t / m + g); the position
  # fixes correct it. d (an external force, a mass error) is a random walk. With the feedback's
  # low-pass (control.feedback_lowpass_hz) every robot of the robustness suite holds for a walk
  # of 0.5..100 and meets every target from 12 to 100 (docs/stability.md, "The feedback's low-pass").
  # With identify_compliance a softer robot (scale c > 1) gets walk / c^1.5, for its lower cable modes.
  tension_sigma_n: 0.5                # std dev of a winch's tension measurement (the load cell's noise)
  disturbance_walk_mps2_per_sqrt_s: 20.0
  # The input's fast part is the acceleration of the tension setpoints CABLE_STATE reports
  # (no load-cell noise in them); the measured tensions correct it through a low-pass of this
  # time constant (what the drums' own dynamics add). The load cells' noise then reaches the
  # loop 2-3x weaker (docs/stability.md, "Where that noise comes from"). 0: measured alone.
  tension_blend_tau_s: 0.05
  compensate_stretch: true            # encoder length + T L / EA: the geometric length under tension T
  # Elastic cables on torque-driven drums: the two cables of a pair share a free length, so
  # they carry the different tensions the moment balance needs only through a small tilt of
  # the platform (a few mrad off-centre), which changes winch lengths by up to ~0.3 mm. The
  # estimator predicts that tilt from the measured winch tensions (moment balance) and
  # removes its length change (libs/estimation, tiltCorrection).
  compensate_tilt: true               # with compensate_stretch
  model_sigma_m: 0.0                  # unmodelled length error, added in quadrature to the encoder sigma
  elastic_model_sigma_m: 3.0e-4       # model_sigma_m for elastic cables (dynamic tilt, drum oscillation)
  # Online identification of the cable compliance (with compensate_stretch): the scale
  # c = EA_model / EA_true of the stretch T L / EA and of the tilt correction, estimated
  # from the length redundancy (6 winches, 3 coordinates) and the measured tensions by a
  # Kalman filter beside the fit (docs/model.md §10). A wrong EA otherwise biases the
  # position by up to ~0.2 mm and destabilises the elastic loop.
  identify_compliance: true
  compliance_scale_min: 0.3           # c is kept within [min, max] (min <= 1 <= max)
  compliance_scale_max: 3.0
  compliance_prior_sigma: 0.5         # std dev of c = 1 at start-up: EA known to within a factor ~2
  compliance_walk_per_sqrt_s: 0.01    # random walk of c: EA drifts (temperature, creep), it does not jump
  compliance_noise_m: 2.0e-5          # residual noise per winch the identification assumes (dynamic tilt,
                                      # drum oscillation, an unmodelled moment such as a centre-of-mass
                                      # offset, which leaves ~10..30 um); residuals that the scale cannot
                                      # explain at this level (a stuck encoder) do not feed it
  # With identify_compliance: the centre of mass's x, y offset from robot.p_MG (a payload off
  # centre), which sets the gravity moment the tilt correction balances. Two more states of the
  # same filter, measured by the same residuals: constant, within robot.com_uncertainty_m
  # (also their prior std dev; 0 there: not identified).
  identify_com_offset: true

planner:
  check_step_s: 0.002                 # every path is checked (box, tensions) at this interval
  segment_s: 0.01                     # piecewise-polynomial segment length for paths that are not polynomials
  max_duration_s: 600.0
  max_waypoints: 100

# CiA 402 servo drives on CANopen, one per winch, in cyclic synchronous torque mode (mode 10):
# read by lcdr-drive-gateway (the CANopen master) and by lcdr-sim --drives canopen (the
# emulated drives). Index i = winch i + 1. Torques 0x6071/0x6077 are per mille of
# rated_torque_nm (INT16): 2.5 N m on the 20 mm drums is 0.125 N of tension per unit and
# +-32767 units reach 4096 N, an upper pair at twice t_max. The torque limit 0x6072 is
# derived: n_k t_max r / G per winch.
drives:
  node_ids: [1, 2, 3, 4, 5, 6]
  gear_ratio: 1.0                     # direct drive [choice]
  rated_torque_nm: 2.5                # 0x6076 [choice]
  zero_offset_counts: [0, 0, 0, 0, 0, 0]   # 0x6064 reading at zero cable length (calibration)
  sdo_timeout_ms: 100.0
  boot_timeout_ms: 10000.0            # the gateway waits this long for every drive's boot-up/heartbeat
  heartbeat_producer_ms: 20           # 0x1017 written to every drive
  heartbeat_timeout_ms: 100.0         # heartbeat consumer: a silent drive -> all drives quick stop
  tpdo_timeout_cycles: 5              # SYNC cycles without a drive's TPDOs -> all drives quick stop
  sync_timeout_ms: 100.0              # emulated drives: no SYNC this long -> the drive faults (EMCY 0x8100)
  # RPDO1 transmission type (0x1400:02, CiA 301): 1 = synchronous, the torque of the command
  # answering sample k acts from SYNC k+1 (one period more delay than the simulator's
  # lockstep, but a constant one); 255 = event-driven, the gateway sends the RPDO as soon as
  # CABLE_CMD arrives and the drive applies it on reception (less delay, but it jitters with
  # the chain's latency). deploy/README.md, "Timing", compares them.
  rpdo_transmission_type: 1

# The DDS bridge (lcdr-dds-bridge), the one door to external supervisors (README.md, "DDS
# bridge"). Optional section; these are the defaults. Loopback only unless a deployment names
# another interface and peers.
dds:
  domain_id: 0                        # DDS domain 0..232; lcdr-dds-bridge --domain overrides
  interfaces: [127.0.0.1]             # UDPv4 bound to these IPv4 addresses only (add the LAN address for other hosts)
  initial_peers: [127.0.0.1]          # unicast discovery (no multicast)
  shared_memory: true                 # plus Fast DDS shared memory between processes of this host
  state_rate_hz: 50.0                 # lcdr/state and rt/lcdr/position, decimated from 1 kHz
  health_rate_hz: 10.0                # lcdr/health
  deadline_ms: 200.0                  # offered deadline on lcdr/state, lcdr/health: a reader notices a silent bridge
  stale_ms: 100.0                     # an input older than this is reported stale (NaN + flag), never repeated
  heartbeat_timeout_ms: 500.0         # a process with no HEARTBEAT for this long is SILENT on lcdr/health
  ack_timeout_ms: 2000.0              # no answer from planner / controller within this: REJECTED
  max_commands_per_s: 20.0            # command flood limit (token bucket rate) ...
  command_burst: 10                   # ... and size
  # security:                         # DDS-Security (PKI-DH, Access-Permissions, AES-GCM-GMAC); README.md
  #   identity_ca: dds/ca.pem         # paths absolute or relative to this file
  #   identity_certificate: dds/bridge_cert.pem
  #   private_key: dds/bridge_key.pem
  #   permissions_ca: dds/ca.pem
  #   governance: dds/governance.p7s
  #   permissions: dds/bridge_permissions.p7s
