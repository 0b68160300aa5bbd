name: stanford
source: "Siciliano et al. 2009, Sec. 2.9.5 (kinematics); d2 = 0.154 m, d6 = 0.263 m and link masses 9.29, 5.01, 4.25, 1.08, 0.63, 0.51 kg from Paul (1981) as listed in the Robotics Toolbox mdl_stanford"
notes: "Centres of mass and inertias chosen (uniform cylinders), not published. Friction and limits chosen; joint 3 is prismatic, its limits in m. The wrist joints carry rotors (3.3e-5 kg m^2, gear ratio 50, as the spherical wrist's), chosen: without them joint 6 has B_66 = 2.3e-4 kg m^2, its viscous friction would stop it within B/F_v = 2.3 ms, shorter than a 5 ms integration step, and a geared wrist's reflected rotor inertia dominates its link's anyway."
convention: standard
gravity: [0.0, 0.0, -9.81]
task_space: [x, y, z, rx, ry, rz]
singularities:
  wrist: {parallel_axes: [3, 5]}
links:
  - joint: revolute
    a: 0
    alpha: -1.5707963267948966
    d: 0
    theta: 0
    mass: 9.29
    com: [0, 0.1, 0]
    inertia: [0.0929, 0.04645, 0.0929, 0, 0, 0]
    friction: {viscous: 2, coulomb: 1}
    limits: {position: [-2.967, 2.967], velocity: 2, torque: 200}
  - joint: revolute
    a: 0
    alpha: 1.5707963267948966
    d: 0.154
    theta: 0
    mass: 5.01
    com: [0, 0, -0.077]
    inertia: [0.017917, 0.017917, 0.016032, 0, 0, 0]
    friction: {viscous: 2, coulomb: 1}
    limits: {position: [-1.7, 1.7], velocity: 2, torque: 200}
  - joint: prismatic
    a: 0
    alpha: 0
    d: 0
    theta: 0
    mass: 4.25
    com: [0, 0, -0.4]
    inertia: [0.227623, 0.227623, 0.001912, 0, 0, 0]
    friction: {viscous: 20, coulomb: 5}
    limits: {position: [0.3, 1], velocity: 0.5, torque: 400}
  - joint: revolute
    a: 0
    alpha: -1.5707963267948966
    d: 0
    theta: 0
    mass: 1.08
    com: [0, 0, 0]
    inertia: [0.001008, 0.000864, 0.001008, 0, 0, 0]
    motor: {mass: 0, inertia: 3.3e-05, gear_ratio: 50}
    friction: {viscous: 0.2, coulomb: 0.1}
    limits: {position: [-3.14159, 3.14159], velocity: 4, torque: 20}
  - joint: revolute
    a: 0
    alpha: 1.5707963267948966
    d: 0
    theta: 0
    mass: 0.63
    com: [0, 0, 0]
    inertia: [0.000382, 0.000386, 0.000382, 0, 0, 0]
    motor: {mass: 0, inertia: 3.3e-05, gear_ratio: 50}
    friction: {viscous: 0.2, coulomb: 0.1}
    limits: {position: [-1.7, 1.7], velocity: 4, torque: 20}
  - joint: revolute
    a: 0
    alpha: 0
    d: 0.263
    theta: 0
    mass: 0.51
    com: [0, 0, -0.1]
    inertia: [0.001815, 0.001815, 0.000229, 0, 0, 0]
    motor: {mass: 0, inertia: 3.3e-05, gear_ratio: 50}
    friction: {viscous: 0.1, coulomb: 0.05}
    limits: {position: [-3.14159, 3.14159], velocity: 4, torque: 10}
