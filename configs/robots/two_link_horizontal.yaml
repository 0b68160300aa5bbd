name: two_link_horizontal
source: "Siciliano et al. 2009, Sec. 7.3.2 (parameters of the worked example), mounted with its plane horizontal: a = 1 m, l = 0.5 m, m_l = 50 kg, I_l = 10 kg m^2, k_r = 100, m_m = 5 kg, I_m = 0.01 kg m^2"
notes: "The textbook arm laid flat: gravity is normal to the plane of motion (a Reacher-like task, the default for RL). The textbook gives only I_l about the axis normal to the plane; ixx and iyy are those of a slender bar along x_i (ixx ~ 0, iyy = izz). Friction zero as in the example. Limits chosen."
convention: standard
gravity: [0.0, 0.0, -9.81]
task_space: [x, y]
singularities:
  elbow: {collinear: [0, 1, 2]}
links:
  - joint: revolute
    a: 1.0
    alpha: 0.0
    d: 0.0
    theta: 0.0
    mass: 50.0
    com: [-0.5, 0.0, 0.0]
    inertia: [0.01, 10.0, 10.0, 0.0, 0.0, 0.0]
    motor: {mass: 5.0, inertia: 0.01, gear_ratio: 100.0}
    friction: {viscous: 0.0, coulomb: 0.0}
    limits: {position: [-3.141592653589793, 3.141592653589793], velocity: 3.0, torque: 2000.0}
  - joint: revolute
    a: 1.0
    alpha: 0.0
    d: 0.0
    theta: 0.0
    mass: 50.0
    com: [-0.5, 0.0, 0.0]
    inertia: [0.01, 10.0, 10.0, 0.0, 0.0, 0.0]
    motor: {mass: 5.0, inertia: 0.01, gear_ratio: 100.0}
    friction: {viscous: 0.0, coulomb: 0.0}
    limits: {position: [-3.141592653589793, 3.141592653589793], velocity: 3.0, torque: 2000.0}
