# A cell with every symmetry of the default one broken, for the system tests (SI units): ball joints off the
# rectangle and at different heights, a full inertia tensor (products of inertia), unequal slider masses per
# positioner, and a nominal pose off the world origin and rotated.
part:
  mass: 4200.0
  inertia: [[18000.0, 2500.0, -1200.0], [2500.0, 33000.0, 800.0], [-1200.0, 800.0, 36000.0]]
gravity: [0.0, 0.0, -9.80665]
nominal_pose:
  position: [0.25, -0.40, 0.15]
  quaternion: [0.0087, -0.0131, 0.0218, 0.999638667]
axis_defaults:
  x: {slider_mass: 500.0, stroke: [-0.150, 0.150], v_max: 0.010, a_max: 0.010, j_max: 0.050, f_max: 5000.0, a_stop: 0.050, j_stop: 1.0}
  y: {slider_mass: 250.0, stroke: [-0.150, 0.150], v_max: 0.010, a_max: 0.010, j_max: 0.050, f_max: 5000.0, a_stop: 0.050, j_stop: 1.0}
  z: {slider_mass: 100.0, stroke: [-0.100, 0.100], v_max: 0.010, a_max: 0.010, j_max: 0.050, f_max: 30000.0, a_stop: 0.050, j_stop: 1.0}
positioners:
  - {name: positioner_1, ball_joint: [3.6, 1.1, -2.3], axes: {x: {slider_mass: 720.0}, z: {slider_mass: 300.0}}}
  - {name: positioner_2, ball_joint: [2.4, -1.9, -1.8], axes: {y: {slider_mass: 90.0}}}
  - {name: positioner_3, ball_joint: [-3.3, -1.2, -2.1], axes: {x: {slider_mass: 380.0}, z: {slider_mass: 60.0}}}
  - {name: positioner_4, ball_joint: [-2.7, 1.7, -2.6]}
