"""armgym.dynamics: the textbook model of serial manipulators (Siciliano et al. 2009, ch. 2, 3, 7).

Pure functions of a frozen :class:`RobotModel` and batched arrays (leading dims are batch dims).
"""

from armgym.dynamics import _numba_cache  # first: where numba caches kernels (before numba)
from armgym.dynamics.equations_of_motion import (
    DynamicsError,
    coriolis_torque,
    forward_dynamics,
    friction_torque,
    gravity_torque,
    inertia_matrix,
    inverse_dynamics,
)
from armgym.dynamics.integrators import StepResult, step, total_energy
from armgym.dynamics.inverse_kinematics import (
    CLIK_METHODS,
    ClikResult,
    IKSolution,
    clik,
    ik_anthropomorphic,
    ik_decoupled,
    ik_spherical_wrist,
    ik_three_link_planar,
    numerical_ik,
    orientation_error,
)
from armgym.dynamics.jacobians import (
    SingularityReport,
    analytical_jacobian,
    euler_rate_matrix,
    geometric_jacobian,
    jacobian_derivative,
    manipulability,
    singularity_report,
)
from armgym.dynamics.kinematics import dh_transform, forward_kinematics, link_frames
from armgym.dynamics.lagrangian import (
    christoffel_symbols,
    coriolis_matrix,
    kinetic_energy,
    potential_energy,
)
from armgym.dynamics.parameters import PARAMETER_NAMES, dynamic_parameters
from armgym.dynamics.regressor import Identification, identify_parameters, regressor
from armgym.dynamics.robot import Link, RobotFileError, RobotModel, library_robots, load_robot
from armgym.dynamics.rotations import (
    axis_angle_to_matrix,
    axis_angle_to_quaternion,
    compose_rotations,
    euler_zyz_to_matrix,
    matrix_to_axis_angle,
    matrix_to_euler_zyz,
    matrix_to_quaternion,
    matrix_to_rpy,
    quaternion_inverse,
    quaternion_multiply,
    quaternion_to_axis_angle,
    quaternion_to_matrix,
    rot_x,
    rot_y,
    rot_z,
    rotation_exp,
    rotation_log,
    rpy_to_matrix,
    skew,
    vee,
)
from armgym.dynamics.statics import (
    JacobianSubspaces,
    contact_torque,
    jacobian_subspaces,
    unbalanced_wrenches,
)
from armgym.dynamics.transforms import (
    compose_transforms,
    homogeneous,
    inverse_transform,
    transform_from_xyz_rpy,
    transform_point,
)
from armgym.dynamics.urdf import to_urdf

__all__ = [name for name in dir() if not name.startswith("_")]
