name: anthropomorphic
source: "Siciliano et al. 2009, Sec. 2.9.2 (kinematics); a2 = a3 = 0.5 m chosen"
notes: "Inertials chosen: link 1 a 10 kg column (r 0.1 m, 0.2 m) along y1 = z0 below the shoulder, links 2 and 3 solid rods along x_i of 8 kg and 5 kg. Friction and limits chosen."
convention: standard
gravity: [0.0, 0.0, -9.81]
task_space: [x, y, z]
singularities:
  elbow: {collinear: [1, 2, 3]}
  shoulder: {point_on_axis: [3, 0]}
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
    a: 0.5
    alpha: 0
    d: 0
    theta: 0
    mass: 5
    com: [-0.25, 0, 0]
    inertia: [0.004, 0.106167, 0.106167, 0, 0, 0]
    friction: {viscous: 0.5, coulomb: 0.3}
    limits: {position: [-3.14159, 3.14159], velocity: 3, torque: 150}
