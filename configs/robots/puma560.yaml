name: puma560
source: "Unimation PUMA 560, standard DH; kinematics, inertials, rotor inertias, gear ratios and motor-side friction from Corke and Armstrong-Helouvry (1994), 'A search for consensus among model parameters reported for the PUMA 560 robot', as in the Robotics Toolbox mdl_puma560 (itself based on Armstrong, Khatib and Burdick 1986). Torque limits from Armstrong et al. 1986."
notes: "Changes from the source, each for a reason: link 1 inertia given only as Iyy = 0.35 (the one that matters, since link 1 spins about y1 = z0); Ixx = Izz = 0.175 are added so the tensor is physical. Link 3 Izz raised from 0.0125 to 0.020, because the published (0.066, 0.086, 0.0125) violates the triangle inequality. Gear ratios taken positive (the published signs only flip the motor direction). Friction referred to the joint side: viscous B G^2, Coulomb the mean of the two published directions times |G|. Velocity limits chosen. Differs from the Robotics Toolbox's DH Puma560, whose d1 = 0.672 m adds a pedestal: here the base frame is at the shoulder (d1 = 0)."
convention: standard
gravity: [0.0, 0.0, -9.81]
task_space: [x, y, z, rx, ry, rz]
singularities:
  wrist: {parallel_axes: [3, 5]}
links:
  - joint: revolute
    a: 0
    alpha: 1.5707963267948966
    d: 0
    theta: 0
    mass: 0
    com: [0, 0, 0]
    inertia: [0.175, 0.35, 0.175, 0, 0, 0]
    motor: {mass: 0, inertia: 0.0002, gear_ratio: 62.6111}
    friction: {viscous: 5.80182, coulomb: 25.9836}
    limits: {position: [-2.79253, 2.79253], velocity: 3, torque: 97.6}
  - joint: revolute
    a: 0.4318
    alpha: 0
    d: 0
    theta: 0
    mass: 17.4
    com: [-0.3638, 0.006, 0.2275]
    inertia: [0.13, 0.524, 0.539, 0, 0, 0]
    motor: {mass: 0, inertia: 0.0002, gear_ratio: 107.815}
    friction: {viscous: 9.49687, coulomb: 10.6198}
    limits: {position: [-1.91986, 1.91986], velocity: 3, torque: 186.4}
  - joint: revolute
    a: 0.0203
    alpha: -1.5707963267948966
    d: 0.15005
    theta: 0
    mass: 4.8
    com: [-0.0203, -0.0141, 0.07]
    inertia: [0.066, 0.086, 0.02, 0, 0, 0]
    motor: {mass: 0, inertia: 0.0002, gear_ratio: 53.7063}
    friction: {viscous: 3.98043, coulomb: 6.3642}
    limits: {position: [-2.35619, 2.35619], velocity: 3, torque: 89.4}
  - joint: revolute
    a: 0
    alpha: 1.5707963267948966
    d: 0.4318
    theta: 0
    mass: 0.82
    com: [0, 0.019, 0]
    inertia: [0.0018, 0.0013, 0.0018, 0, 0, 0]
    motor: {mass: 0, inertia: 3.3e-05, gear_ratio: 76.0364}
    friction: {viscous: 0.411645, coulomb: 1.06831}
    limits: {position: [-4.64258, 4.64258], velocity: 5, torque: 24.2}
  - joint: revolute
    a: 0
    alpha: -1.5707963267948966
    d: 0
    theta: 0
    mass: 0.34
    com: [0, 0, 0]
    inertia: [0.0003, 0.0004, 0.0003, 0, 0, 0]
    motor: {mass: 0, inertia: 3.3e-05, gear_ratio: 71.923}
    friction: {viscous: 0.427283, coulomb: 0.854445}
    limits: {position: [-1.74533, 1.74533], velocity: 5, torque: 20.1}
  - joint: revolute
    a: 0
    alpha: 0
    d: 0
    theta: 0
    mass: 0.09
    com: [0, 0, 0.032]
    inertia: [0.00015, 0.00015, 4.0e-05, 0, 0, 0]
    motor: {mass: 0, inertia: 3.3e-05, gear_ratio: 76.686}
    friction: {viscous: 0.215823, coulomb: 0.55444}
    limits: {position: [-4.64258, 4.64258], velocity: 5, torque: 21.3}
