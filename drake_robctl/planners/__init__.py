"""drake_robctl.planners: trajectory planners (Robotics Toolbox semantics, Drake machinery).

Joint space: :func:`jtraj` (quintic), :func:`lspb` / :func:`lspb_joint` (trapezoidal).
Workspace: :func:`ctraj`, :func:`cartesian_line`, :func:`cartesian_circle`, and
:func:`to_joint_trajectory` (Puma 560 analytic IK on one branch).  Every result is a value
object (:class:`JointTrajectory`, :class:`CartesianTrajectory`) with an exact Drake
interpolant and a ``to_source()`` method giving a Drake source system
(:class:`JointTrajectorySource`, :class:`CartesianTrajectorySource`).
"""

from drake_robctl.planners.cartesian import (
    SingularPathWarning,
    UnreachablePathError,
    cartesian_circle,
    cartesian_line,
    ctraj,
    ctraj_source,
    to_joint_trajectory,
)
from drake_robctl.planners.joint_space import (
    jtraj,
    jtraj_source,
    lspb,
    lspb_joint,
    lspb_joint_source,
    lspb_polynomial,
)
from drake_robctl.planners.rectangle import (
    RECTANGLE_PLANES,
    RectanglePath,
    rectangle_joint_trajectory,
    rectangle_path,
)
from drake_robctl.planners.sources import CartesianTrajectorySource, JointTrajectorySource
from drake_robctl.planners.trajectory import CartesianTrajectory, JointTrajectory
from drake_robctl.planners.uv_lamp import (
    LAMP_HALF_ANGLE,
    Coverage,
    CylinderFootprint,
    CylindricalPatch,
    PlanarPatch,
    SurfaceGrid,
    coverage,
    cylinder_footprint,
    lamp_pyramid_contains,
    lamp_surface_errors,
    lit_points,
    plane_footprint_side,
)
from drake_robctl.planners.uv_scan import (
    BRANCH_PREFERENCE,
    UVScanPlan,
    plan_cylinder_scan,
    plan_plane_scan,
    scan_joint_trajectory,
)

__all__ = [
    "JointTrajectory", "CartesianTrajectory",
    "jtraj", "lspb", "lspb_joint", "lspb_polynomial",
    "ctraj", "cartesian_line", "cartesian_circle",
    "to_joint_trajectory", "UnreachablePathError", "SingularPathWarning",
    "JointTrajectorySource", "CartesianTrajectorySource",
    "jtraj_source", "lspb_joint_source", "ctraj_source",
    "PlanarPatch", "CylindricalPatch", "SurfaceGrid", "UVScanPlan", "Coverage", "CylinderFootprint",
    "LAMP_HALF_ANGLE", "BRANCH_PREFERENCE", "plan_plane_scan", "plan_cylinder_scan", "coverage",
    "lit_points", "lamp_pyramid_contains", "lamp_surface_errors", "plane_footprint_side",
    "cylinder_footprint", "scan_joint_trajectory",
    "RECTANGLE_PLANES", "RectanglePath", "rectangle_path", "rectangle_joint_trajectory",
]
