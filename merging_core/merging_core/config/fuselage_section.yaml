# Default cell: a narrow-body fuselage barrel section on four 3-axis positioners (SI units).
# Source of the numbers: ../shared/notes/domain.md §2. "estimate" marks numbers that are assumed, not measured.
part:
  mass: 5000.0                       # kg, estimate ("several tonnes")
  inertia: [20000.0, 36667.0, 36667.0]  # kg m^2 about the CoM, part axes; thin shell R 2.0 m, L 8.0 m (estimate)
gravity: [0.0, 0.0, -9.80665]        # m/s^2, world frame
nominal_pose:                        # pose at which every axis coordinate is zero (part frame = world frame)
  position: [0.0, 0.0, 0.0]          # m
  quaternion: [0.0, 0.0, 0.0, 1.0]   # x, y, z, w
# a_stop, j_stop: e-stop limits of a coordinated stop (m/s^2, m/s^3), estimates: 5 x a_max and 20 x j_max
axis_defaults:
  x: {slider_mass: 500.0, stroke: [-0.150, 0.150], v_max: 0.010, a_max: 0.010, j_max: 0.050, f_max: 5000.0, a_stop: 0.050, j_stop: 1.0}   # all estimates
  y: {slider_mass: 250.0, stroke: [-0.150, 0.150], v_max: 0.010, a_max: 0.010, j_max: 0.050, f_max: 5000.0, a_stop: 0.050, j_stop: 1.0}   # all estimates
  z: {slider_mass: 100.0, stroke: [-0.100, 0.100], v_max: 0.010, a_max: 0.010, j_max: 0.050, f_max: 30000.0, a_stop: 0.050, j_stop: 1.0}  # all estimates
# supervision: {path_tolerance: m, heartbeat_timeout: s, internal_force_alarm: N, authority_lead: s} may set what
# makes the drivers stop the cell; omitted here, so the defaults of merging_core.system_model.Supervision hold
# (0.2 mm, 400 ms, 1 kN, 800 ms).
positioners:                         # ball-joint centres in the part frame, m (estimate: 6 m x 3 m rectangle, 2 m below the CoM)
  - {name: positioner_1, ball_joint: [3.0, 1.5, -2.0]}
  - {name: positioner_2, ball_joint: [3.0, -1.5, -2.0]}
  - {name: positioner_3, ball_joint: [-3.0, -1.5, -2.0]}
  - {name: positioner_4, ball_joint: [-3.0, 1.5, -2.0]}
# canopen: {interface, channels, node_ids, master_node_id, sync_period, heartbeat_period, increments_per_metre}
# configures the cia402 backend's buses (one per positioner); omitted here, so the defaults of
# merging_core.system_model.Canopen hold: socketcan on can0..can3, drives 11-13, 21-23, 31-33, 41-43 (x, y, z),
# master 127, SYNC every 40 ms, heartbeats every 100 ms, 1e8 increments per metre (10 nm).
# Measurement-assisted alignment: a laser tracker on the floor and six reflector targets on the part (part frame,
# m; estimates), measured one after another; noise from the tracker's MPE (merging_core.system_model.Metrology).
metrology:
  tracker_position: [0.0, -6.0, -1.0]     # m, world: 6 m beside the part, 1 m below its CoM (estimate)
  targets:
    t1: [3.5, -2.0, 0.5]
    t2: [3.5, -2.0, -1.2]
    t3: [0.0, -2.0, 1.6]
    t4: [-3.5, -2.0, 0.5]
    t5: [-3.5, -2.0, -1.2]
    t6: [0.2, -2.0, -1.8]
  measurement_rate: 40.0                 # Hz, one target after another
  correction_limit: 0.002                # m: a larger correction is refused (a wrong measurement)
