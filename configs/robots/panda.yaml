name: panda
source: "Franka Emika Panda, modified (Craig) DH from the Franka Control Interface documentation; limits from libfranka; inertials from franka_description, identified by Gaz, Cognetti, Oliva, Robuffo Giordano and De Luca (2019), 'Dynamic identification of the Franka Emika Panda robot with retrieval of feasible parameters using penalty-based optimization', IEEE RA-L 4(4)"
notes: "The 7-DoF redundant arm of the library. Link frames are Craig's, which coincide with franka_description's link frames; the tool frame is the flange (d = 0.107 m). Rotor inertias are not published (set to zero); friction values are chosen round numbers, not the identified sigmoid model. Differs from the Robotics Toolbox's DH Panda, which has the same masses and inertias but no centres of mass (all at the link origins) and whose tool adds the hand (0.103 m, turned -45 deg) beyond the flange."
convention: modified
gravity: [0.0, 0.0, -9.81]
task_space: [x, y, z, rx, ry, rz]
tool: {xyz: [0.0, 0.0, 0.107], rpy: [0.0, 0.0, 0.0]}
links:
  - joint: revolute
    a: 0
    alpha: 0
    d: 0.333
    theta: 0.0
    mass: 4.970684
    com: [0.003875, 0.002081, -0.04762]
    inertia: [0.70337, 0.70661, 0.009117, -0.000139, 0.006772, 0.019169]
    friction: {viscous: 0.2, coulomb: 0.3}
    limits: {position: [-2.8973, 2.8973], velocity: 2.175, torque: 87.0}
  - joint: revolute
    a: 0
    alpha: -1.5707963267948966
    d: 0
    theta: 0.0
    mass: 0.646926
    com: [-0.003141, -0.02872, 0.003495]
    inertia: [0.007962, 0.02811, 0.025995, -0.003925, 0.010254, 0.000704]
    friction: {viscous: 0.2, coulomb: 0.3}
    limits: {position: [-1.7628, 1.7628], velocity: 2.175, torque: 87.0}
  - joint: revolute
    a: 0
    alpha: 1.5707963267948966
    d: 0.316
    theta: 0.0
    mass: 3.228604
    com: [0.027518, 0.039252, -0.066502]
    inertia: [0.037242, 0.036155, 0.01083, -0.004761, -0.011396, -0.012805]
    friction: {viscous: 0.2, coulomb: 0.3}
    limits: {position: [-2.8973, 2.8973], velocity: 2.175, torque: 87.0}
  - joint: revolute
    a: 0.0825
    alpha: 1.5707963267948966
    d: 0
    theta: 0.0
    mass: 3.587895
    com: [-0.05317, 0.104419, 0.027454]
    inertia: [0.025853, 0.019552, 0.028323, 0.007796, -0.001332, 0.008641]
    friction: {viscous: 0.2, coulomb: 0.3}
    limits: {position: [-3.0718, -0.0698], velocity: 2.175, torque: 87.0}
  - joint: revolute
    a: -0.0825
    alpha: -1.5707963267948966
    d: 0.384
    theta: 0.0
    mass: 1.225946
    com: [-0.011953, 0.041065, -0.038437]
    inertia: [0.035549, 0.029474, 0.008627, -0.002117, -0.004037, 0.000229]
    friction: {viscous: 0.1, coulomb: 0.2}
    limits: {position: [-2.8973, 2.8973], velocity: 2.61, torque: 12.0}
  - joint: revolute
    a: 0
    alpha: 1.5707963267948966
    d: 0
    theta: 0.0
    mass: 1.666555
    com: [0.060149, -0.014117, -0.010517]
    inertia: [0.001964, 0.004354, 0.005433, 0.000109, -0.001158, 0.000341]
    friction: {viscous: 0.1, coulomb: 0.2}
    limits: {position: [-0.0175, 3.7525], velocity: 2.61, torque: 12.0}
  - joint: revolute
    a: 0.088
    alpha: 1.5707963267948966
    d: 0
    theta: 0.0
    mass: 0.735522
    com: [0.010517, -0.004252, 0.061597]
    inertia: [0.012516, 0.010027, 0.004815, -0.000428, -0.001196, -0.000741]
    friction: {viscous: 0.1, coulomb: 0.2}
    limits: {position: [-2.8973, 2.8973], velocity: 2.61, torque: 12.0}
