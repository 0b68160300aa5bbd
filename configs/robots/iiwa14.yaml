name: iiwa14
source: "KUKA LBR iiwa 14 R820: joint ranges, speeds and torques from KUKA's LBR iiwa specification (+-170/120/170/120/170/120/175 deg; 85/85/100/75/130/135/135 deg/s; 320/320/176/176/110/40/40 N m); masses, centres of mass and inertias of pybullet_data's kuka_iiwa/model.urdf (from Drake's iiwa14 model), put into standard DH by armgym's to_dh, which gives KUKA's d1 = 0.36, d3 = 0.42, d5 = 0.40, d7 = 0.126 m"
notes: "Frame 7 is the media flange, 0.045 m beyond the URDF's link 7 frame, so that d7 = 0.126 m as in KUKA's DH. The URDF's joint damping (0.5 N m s/rad on every joint) is not KUKA's and is left out. KUKA publishes no rotor data: each joint gets a chosen reflected rotor inertia k_r^2 I_m = 0.1 kg m^2 (I_m = 1e-5 kg m^2, k_r = 100), as the UR5e; without it the 0.3 kg link 7 under its 40 N m spins up a thousand times past its speed limit within a second of random torques. No friction is modelled. The Robotics Toolbox has no DH model of the iiwa (its DH LWR4 is the older KUKA LWR 4; its LBR is a URDF model)."
convention: standard
gravity: [0.0, 0.0, -9.81]
task_space: [x, y, z, rx, ry, rz]
links:
  - joint: revolute
    a: 0.0
    alpha: -1.5707963267948966
    d: 0.36
    theta: 0.0
    mass: 4.0
    com: [0.0, 0.0825, -0.03]
    inertia: [0.1, 0.02, 0.09, 0.0, 0.0, 0.0]
    motor: {inertia: 1.0e-5, gear_ratio: 100.0}
    limits: {position: [-2.9670597283903604, 2.9670597283903604], velocity: 1.4835298641951802, torque: 320.0}
  - joint: revolute
    a: 0.0
    alpha: 1.5707963267948966
    d: 0.0
    theta: 0.0
    mass: 4.0
    com: [-0.0003, 0.042, 0.059]
    inertia: [0.05, 0.044, 0.018, 0.0, 0.0, 0.0]
    motor: {inertia: 1.0e-5, gear_ratio: 100.0}
    limits: {position: [-2.0943951023931953, 2.0943951023931953], velocity: 1.4835298641951802, torque: 320.0}
  - joint: revolute
    a: 0.0
    alpha: 1.5707963267948966
    d: 0.42
    theta: 0.0
    mass: 3.0
    com: [0.0, -0.0855, -0.03]
    inertia: [0.08, 0.01, 0.075, 0.0, 0.0, 0.0]
    motor: {inertia: 1.0e-5, gear_ratio: 100.0}
    limits: {position: [-2.9670597283903604, 2.9670597283903604], velocity: 1.7453292519943295, torque: 176.0}
  - joint: revolute
    a: 0.0
    alpha: -1.5707963267948966
    d: 0.0
    theta: 0.0
    mass: 2.7
    com: [0.0, -0.034, 0.067]
    inertia: [0.03, 0.029, 0.01, 0.0, 0.0, 0.0]
    motor: {inertia: 1.0e-5, gear_ratio: 100.0}
    limits: {position: [-2.0943951023931953, 2.0943951023931953], velocity: 1.3089969389957472, torque: 176.0}
  - joint: revolute
    a: 0.0
    alpha: -1.5707963267948966
    d: 0.4
    theta: 0.0
    mass: 1.7
    com: [-0.0001, 0.1395, -0.021]
    inertia: [0.02, 0.005, 0.018, 0.0, 0.0, 0.0]
    motor: {inertia: 1.0e-5, gear_ratio: 100.0}
    limits: {position: [-2.9670597283903604, 2.9670597283903604], velocity: 2.2689280275926285, torque: 110.0}
  - joint: revolute
    a: 0.0
    alpha: 1.5707963267948966
    d: 0.0
    theta: 0.0
    mass: 1.8
    com: [0.0, 0.0004, 0.0006]
    inertia: [0.005, 0.0047, 0.0036, 0.0, 0.0, 0.0]
    motor: {inertia: 1.0e-5, gear_ratio: 100.0}
    limits: {position: [-2.0943951023931953, 2.0943951023931953], velocity: 2.356194490192345, torque: 40.0}
  - joint: revolute
    a: 0.0
    alpha: 0.0
    d: 0.126
    theta: 0.0
    mass: 0.3
    com: [0.0, 0.0, -0.025]
    inertia: [0.001, 0.001, 0.001, 0.0, 0.0, 0.0]
    motor: {inertia: 1.0e-5, gear_ratio: 100.0}
    limits: {position: [-3.0543261909900767, 3.0543261909900767], velocity: 2.356194490192345, torque: 40.0}
