name: ur5e
source: "Universal Robots UR5e: standard DH, masses and centres of mass from Universal Robots, 'DH parameters for calculations of kinematics and dynamics' (universal-robots.com/articles/ur/application-installation/dh-parameters-for-calculations-of-kinematics-and-dynamics); joint ranges, speeds and torques from the UR5e technical specifications (+-360 deg, 180 deg/s, 150 Nm for joints 1-3 and 28 Nm for joints 4-6)"
notes: "Universal Robots publishes no inertia tensors: each link's inertia is a uniform solid cylinder about its centre of mass (the library rule), radius and length 0.060/0.12 m about y1 (shoulder), 0.054/0.425 m and 0.040/0.3922 m along x (upper arm, forearm), 0.045/0.09 m about z (wrists 1 and 2), 0.0375/0.0345 m about z (flange). Rotors: UR publishes none; each joint gets a reflected rotor inertia k_r^2 I_m = 0.1 kg m^2 (I_m = 1e-5 kg m^2, k_r = 100), the armature of MuJoCo Menagerie's ur5e.xml (untuned there too). Without it the 0.4 kg wrists under their 28 N m reach a thousand times their speed limit within a second of random torques. No friction is modelled. Differs from the Robotics Toolbox's DH UR5e: there a3 = -0.39225 m (the UR5's value, UR's UR5e table gives -0.3922 m), and it has masses and centres of mass but no inertias or limits."
convention: standard
gravity: [0.0, 0.0, -9.81]
task_space: [x, y, z, rx, ry, rz]
links:
  - joint: revolute
    a: 0
    alpha: 1.5707963267948966
    d: 0.1625
    theta: 0.0
    mass: 3.761
    com: [0.0, -0.02561, 0.00193]
    inertia: [0.0078981, 0.0067698, 0.0078981, 0.0, 0.0, 0.0]
    motor: {inertia: 1.0e-5, gear_ratio: 100.0}
    limits: {position: [-6.283185307179586, 6.283185307179586], velocity: 3.141592653589793, torque: 150.0}
  - joint: revolute
    a: -0.425
    alpha: 0
    d: 0
    theta: 0.0
    mass: 8.058
    com: [0.2125, 0.0, 0.11336]
    inertia: [0.011748564, 0.1271639695, 0.1271639695, 0.0, 0.0, 0.0]
    motor: {inertia: 1.0e-5, gear_ratio: 100.0}
    limits: {position: [-6.283185307179586, 6.283185307179586], velocity: 3.141592653589793, torque: 150.0}
  - joint: revolute
    a: -0.3922
    alpha: 0
    d: 0
    theta: 0.0
    mass: 2.846
    com: [0.15, 0.0, 0.0265]
    inertia: [0.0022768, 0.037619575887, 0.037619575887, 0.0, 0.0, 0.0]
    motor: {inertia: 1.0e-5, gear_ratio: 100.0}
    limits: {position: [-6.283185307179586, 6.283185307179586], velocity: 3.141592653589793, torque: 150.0}
  - joint: revolute
    a: 0
    alpha: 1.5707963267948966
    d: 0.1333
    theta: 0.0
    mass: 1.37
    com: [0.0, -0.0018, 0.01634]
    inertia: [0.0016183125, 0.0016183125, 0.001387125, 0.0, 0.0, 0.0]
    motor: {inertia: 1.0e-5, gear_ratio: 100.0}
    limits: {position: [-6.283185307179586, 6.283185307179586], velocity: 3.141592653589793, torque: 28.0}
  - joint: revolute
    a: 0
    alpha: -1.5707963267948966
    d: 0.0997
    theta: 0.0
    mass: 1.3
    com: [0.0, 0.0018, 0.01634]
    inertia: [0.001535625, 0.001535625, 0.00131625, 0.0, 0.0, 0.0]
    motor: {inertia: 1.0e-5, gear_ratio: 100.0}
    limits: {position: [-6.283185307179586, 6.283185307179586], velocity: 3.141592653589793, torque: 28.0}
  - joint: revolute
    a: 0
    alpha: 0
    d: 0.0996
    theta: 0.0
    mass: 0.365
    com: [0.0, 0.0, -0.001159]
    inertia: [0.00016452375, 0.00016452375, 0.000256640625, 0.0, 0.0, 0.0]
    motor: {inertia: 1.0e-5, gear_ratio: 100.0}
    limits: {position: [-6.283185307179586, 6.283185307179586], velocity: 3.141592653589793, torque: 28.0}
