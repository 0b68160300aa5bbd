name: spherical_wrist
source: "Siciliano et al. 2009, Sec. 2.9.4 (kinematics); d6 = 0.1 m chosen"
notes: "A standalone wrist (frame 0 plays the role of frame 3). Inertials chosen: short cylinders of 1.0, 0.8, 0.5 kg; rotors of 3.3e-5 kg m^2 with gear ratio 50 so that B stays positive definite. Friction and limits chosen."
convention: standard
gravity: [0.0, 0.0, -9.81]
task_space: [rx, ry, rz]
singularities:
  wrist: {parallel_axes: [0, 2]}
links:
  - joint: revolute
    a: 0
    alpha: -1.5707963267948966
    d: 0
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
