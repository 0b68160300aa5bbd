name: anthropomorphic_spherical_wrist
source: "Siciliano et al. 2009, Sec. 2.9.7 (kinematics); a2 = d4 = 0.5 m, d6 = 0.1 m chosen"
notes: "Inertials chosen as for the anthropomorphic arm and the spherical wrist in this library (forearm: 5 kg rod along z3). Friction and limits chosen."
convention: standard
gravity: [0.0, 0.0, -9.81]
task_space: [x, y, z, rx, ry, rz]
singularities:
  elbow: {collinear: [1, 2, 4]}
  shoulder: {point_on_axis: [4, 0]}
  wrist: {parallel_axes: [3, 5]}
links:
  - joint: revolute
    a: 0
    alpha: 1.5707963267948966
    d: 0
    theta: 0
    mass: 10
    com: [0, -0.1, 0]
    inertia: [0.058333, 0.05, 0.058333, 0, 0, 0]
    friction: {viscous: 1, coulomb: 0.5}
    limits: {position: [-3.14159, 3.14159], velocity: 3, torque: 300}
  - joint: revolute
    a: 0.5
    alpha: 0
    d: 0
    theta: 0
    mass: 8
    com: [-0.25, 0, 0]
    inertia: [0.01, 0.171667, 0.171667, 0, 0, 0]
    friction: {viscous: 1, coulomb: 0.5}
    limits: {position: [-3.14159, 3.14159], velocity: 3, torque: 300}
  - joint: revolute
    a: 0
    alpha: 1.5707963267948966
    d: 0
    theta: 0
    mass: 5
    com: [0, 0, 0.25]
    inertia: [0.106167, 0.106167, 0.004, 0, 0, 0]
    friction: {viscous: 0.5, coulomb: 0.3}
    limits: {position: [-3.14159, 3.14159], velocity: 3, torque: 150}
  - joint: revolute
    a: 0
    alpha: -1.5707963267948966
    d: 0.5
    theta: 0
    mass: 1
    com: [0, 0, 0]
    inertia: [0.000933, 0.0008, 0.000933, 0, 0, 0]
    motor: {mass: 0, inertia: 3.3e-05, gear_ratio: 50}
    friction: {viscous: 0.1, coulomb: 0.05}
    limits: {position: [-3.14159, 3.14159], velocity: 5, torque: 20}
  - joint: revolute
    a: 0
    alpha: 1.5707963267948966
    d: 0
    theta: 0
    mass: 0.8
    com: [0, 0, 0]
    inertia: [0.000485, 0.00049, 0.000485, 0, 0, 0]
    motor: {mass: 0, inertia: 3.3e-05, gear_ratio: 50}
    friction: {viscous: 0.1, coulomb: 0.05}
    limits: {position: [-2, 2], velocity: 5, torque: 20}
  - joint: revolute
    a: 0
    alpha: 0
    d: 0.1
    theta: 0
    mass: 0.5
    com: [0, 0, -0.05]
    inertia: [0.000529, 0.000529, 0.000225, 0, 0, 0]
    motor: {mass: 0, inertia: 3.3e-05, gear_ratio: 50}
    friction: {viscous: 0.1, coulomb: 0.05}
    limits: {position: [-3.14159, 3.14159], velocity: 5, torque: 10}
