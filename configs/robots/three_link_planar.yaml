name: three_link_planar
source: "Siciliano et al. 2009, Sec. 2.9.1 (kinematics); link lengths 0.5, 0.4, 0.3 m chosen"
notes: "Inertials chosen: each link a uniform solid aluminium-like rod of 10 kg/m, radius 0.03 m, along x_i (com at -a_i/2). Vertical plane, gravity along -y0. Friction and limits chosen."
convention: standard
gravity: [0.0, -9.81, 0.0]
task_space: [x, y, rz]
singularities:
  elbow: {collinear: [0, 1, 2]}
links:
  - joint: revolute
    a: 0.5
    alpha: 0.0
    d: 0
    theta: 0.0
    mass: 5
    com: [-0.25, 0, 0]
    inertia: [0.00225, 0.105292, 0.105292, 0, 0, 0]
    friction: {viscous: 0.5, coulomb: 0.2}
    limits: {position: [-3.14159, 3.14159], velocity: 4, torque: 150}
  - joint: revolute
    a: 0.4
    alpha: 0.0
    d: 0
    theta: 0.0
    mass: 4
    com: [-0.2, 0, 0]
    inertia: [0.0018, 0.054233, 0.054233, 0, 0, 0]
    friction: {viscous: 0.5, coulomb: 0.2}
    limits: {position: [-3.14159, 3.14159], velocity: 4, torque: 80}
  - joint: revolute
    a: 0.3
    alpha: 0.0
    d: 0
    theta: 0.0
    mass: 3
    com: [-0.15, 0, 0]
    inertia: [0.00135, 0.023175, 0.023175, 0, 0, 0]
    friction: {viscous: 0.5, coulomb: 0.2}
    limits: {position: [-3.14159, 3.14159], velocity: 4, torque: 30}
