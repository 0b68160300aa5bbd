"""The named layouts of the arrays the compiled kernels (:mod:`armgym.dynamics.kernels`) read.

The only module outside ``kernels`` whose text the kernels depend on (numba freezes these
constants into them), so the numba cache is keyed by it too (:mod:`armgym.dynamics._numba_cache`).

- The packed model (``parameters.pack``), one flat float64 array: a global block, then one block
  of ``J_SIZE`` per joint.
- The actuation-and-bounds record ``ctrl`` (``CTRL_ROWS``, n) of the simulation kernels.
- The contact-plane record (``PLANE_SIZE``,), one per simulated robot.
- The control modes of the simulation kernels.
"""

# packed model, global block: base and tool transforms (3 x 4 each, row-major), gravity (3)
G_BASE, G_TOOL, G_GRAV, G_SIZE = 0, 12, 24, 27
# per joint: DH a, cos/sin alpha, the kind of link transform (KIND_*), theta offset, d offset,
# 1 for revolute; mass, first moment (3), inertia about the frame origin (3 x 3), rotor inertia,
# gear ratio, viscous and Coulomb friction; the joint frame's origin transform (3 x 4, row-major;
# read for KIND_GENERAL only)
J_A, J_CA, J_SA, J_KIND, J_THETA, J_D, J_REV = 0, 1, 2, 3, 4, 5, 6
J_M, J_H, J_I, J_IM, J_KR, J_FV, J_FS = 7, 8, 11, 20, 21, 22, 23
J_ORIGIN = 24
J_SIZE = 36
#: link transform kinds: standard DH (Rot_x Trans_x after the joint), general (a rigid origin
#: transform before the joint: URDF joints, and modified DH with origin = Rot_x(alpha) Trans_x(a))
KIND_STANDARD, KIND_GENERAL = 0, 2

#: actuation of the simulation: the command is a torque, or a PD target (position, velocity)
CONTROL_TORQUE, CONTROL_POSITION, CONTROL_VELOCITY = 0, 1, 2
#: ``ctrl`` rows: PD gains, torque limit, and the bounds |qd| <= CTRL_QD_BOUND,
#: CTRL_Q_LOW <= q <= CTRL_Q_HIGH beyond which a step fails (STATUS_EXPLODED / STATUS_OUT_OF_RANGE)
CTRL_KP, CTRL_KD, CTRL_TAU_MAX, CTRL_QD_BOUND, CTRL_Q_LOW, CTRL_Q_HIGH = 0, 1, 2, 3, 4, 5
CTRL_ROWS = 6
#: plane record columns: active flag (1.0 or 0.0), unit normal (3, out of the surface), a point
#: on it (3) [m], stiffness k [N/m], damping d [N s/m], friction coefficient mu
PLANE_ACTIVE, PLANE_NORMAL, PLANE_POINT = 0, 1, 4
PLANE_STIFFNESS, PLANE_DAMPING, PLANE_FRICTION = 7, 8, 9
PLANE_SIZE = 10
