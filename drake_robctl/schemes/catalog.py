"""The catalog of block schemes: every figure of the documents that the package draws.

One explicit list (:data:`CATALOG`), the single source of ``robctl diagrams``,
``diagrams/INDEX.md`` and the diagram tests.  Each entry names the document, the figure it
mirrors, a title and the builder that makes it with the document's default settings
(``build() -> Scheme``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from ..registry import Registry, UnknownIdError
from . import controller_insides, joint_space, joint_via_ik, stewart, uv_scan, workspace
from . import puma_disturbance_observer as dob_puma
from . import servo_disturbance_observer as dob_servo

__all__ = ["SchemeEntry", "CATALOG", "SCHEMES", "UnknownSchemeError"]


class UnknownSchemeError(UnknownIdError):
    """A block-scheme name that is not in the catalog; the message lists the valid ones."""


@dataclass(frozen=True)
class SchemeEntry:
    """One block scheme of a source document.

    Attributes
    ----------
    name : str
        File stem of the picture (``diagrams/<name>.svg``).
    document : str
        Source document (``"001"``, ``"002"``, ``"003"``).
    figure : str
        The figure it mirrors, e.g. ``"Fig. 3.1"``.
    title : str
        What the scheme is.
    build : callable
        ``build() -> Scheme`` with the document's default settings.
    max_depth : int
        Depth at which nested diagrams are expanded in the picture.
    """

    name: str
    document: str
    figure: str
    title: str
    build: Callable
    max_depth: int = 1


# The entries, in document order.  Each builder is called with the document's settings.
CATALOG: tuple[SchemeEntry, ...] = (
    # ---- document 001, chapters 2-4 (joint space) ----------------------------------------
    SchemeEntry("pd_gravity_linear", "001", "§2.2",
                "PD + gravity compensation tracking the straight segment "
                "(Simulink Scheme Linear trajectory)",
                joint_space.default_pd_gravity_linear),
    SchemeEntry("pd_gravity_circular", "001", "§2.3",
                "PD + gravity compensation tracking the circle (Simulink Scheme Circular trajectory)",
                joint_space.default_pd_gravity_circular),
    SchemeEntry("inverse_dynamics", "001", "Fig. 3.1",
                "inverse dynamics control of the (uncertain) Puma along a jtraj "
                "(Simulink inverse dynamic scheme)",
                joint_space.default_inverse_dynamics),
    SchemeEntry("inverse_dynamics_controller", "001", "Fig. 3.2",
                "inside the inverse dynamics controller: y = q̈d + Kp q̃ + Kd q̃̇, "
                "u = M̂(q) y + n̂(q, q̇) (Simulink controller inverse dynamic scheme)",
                controller_insides.default_inverse_dynamics_controller),
    SchemeEntry("sliding_mode", "001", "Fig. 4.1",
                "robust sliding-mode control of the uncertain Puma along a jtraj, with scopes of "
                "z and V (Simulink robust control scheme)",
                joint_space.default_sliding_mode),
    SchemeEntry("sliding_mode_compensation", "001", "Fig. 4.2",
                "inside the sliding-mode controller: z = DᵀQξ, robust compensation w(z), "
                "y = q̈d + Kp q̃ + Kd q̃̇ + w, u = M̂ y + n̂ (Simulink compensation control scheme)",
                controller_insides.default_sliding_mode_compensation),
    # ---- end 001 chapters 2-4 -------------------------------------------------------------
    # ---- document 001, chapters 5-6 (workspace, UV-lamp scanning) -------------------------
    SchemeEntry("ch5_workspace_pd_gravity", "001", "Fig. 5.1",
                "PD + gravity compensation in the workspace: u = Jᵀ(Kp e − Kd J q̇) + ĝ(q), pose error "
                "with orientation",
                lambda: workspace.workspace_pd_gravity_loop(workspace.chapter5_pose_trajectory())),
    SchemeEntry("ch5_workspace_inverse_dynamics", "001", "ch. 5",
                "inverse dynamics in the workspace: u = M̂ J⁻¹(ẍd + Kd ė + Kp e − J̇q̇) + n̂, damped "
                "inverse reported",
                lambda: workspace.workspace_inverse_dynamics_loop(
                    workspace.chapter5_pose_trajectory())),
    SchemeEntry("ch5_joint_via_ik", "001", "ch. 5.1",
                "workspace trajectory → analytic IK at a lower rate → linear interpolation → joint PD "
                "+ gravity",
                lambda: joint_via_ik.joint_via_ik_loop(workspace.chapter5_pose_trajectory()),
                max_depth=2),
    SchemeEntry("ch6_uv_scan_closed_loop", "001", "ch. 6",
                "UV scan: planned lamp trajectory → IK on one branch → joint trajectory source → "
                "inverse dynamics → Puma 560",
                lambda: uv_scan.uv_scan_loop(uv_scan.table_scan_joint_trajectory())),
    # ---- end 001 chapters 5-6 -------------------------------------------------------------
    # ---- document 003 (disturbance observers) ---------------------------------------------
    SchemeEntry(
        name="dob_fig3_siso_pd_observer", document="003", figure="Figs. 1-3",
        title="Servomechanism with P-D controller and disturbance observer (integrator model "
              "driven by the basic control variable, velocity as intermediate variable, gain M̂ "
              "as final control element, step load)",
        build=dob_servo.fig3_servo_pd_observer),
    SchemeEntry(
        name="dob_fig3_siso_pd_observer_discrete", document="003", figure="Figs. 3 and 7 (one joint)",
        title="The same servomechanism as the paper implements it: discrete P-D controller and "
              "discrete disturbance observer (numerical integrator), both sampled at 1 ms",
        build=dob_servo.fig3_servo_pd_observer_discrete),
    SchemeEntry(
        name="dob_fig3_siso_pd_alone", document="003", figure="Fig. 3 (observer removed)",
        title="The same servomechanism with P-D control alone (the reference of eq. 7)",
        build=dob_servo.fig3_servo_pd_alone),
    SchemeEntry(
        name="dob_fig7_puma_pd_observer", document="003", figure="Fig. 7",
        title="Puma rectangle: bank of discrete P-D controllers with disturbance observers "
              "(numerical-integrator models), ωr = 1000 1/s, Ts = 1 ms, on the continuous robot",
        build=dob_puma.fig7_puma_pd_observer),
    SchemeEntry(
        name="dob_fig7_puma_two_rate", document="003", figure="Fig. 7 at two rates (Fig. 9, dotted)",
        title="The same bank in the paper's two-rate setting: P-D controllers at Ts = 1 ms, "
              "disturbance observers at 2 ms (ωr·Ts = 2, the paper's stability limit)",
        build=dob_puma.fig7_puma_two_rate),
    SchemeEntry(
        name="dob_fig8_puma_pd_gravity", document="003", figure="Fig. 8 (broken lines)",
        title="Puma rectangle: discrete P-D controllers with exact gravity feed-forward "
              "τ̂_d = g(q_d)",
        build=dob_puma.fig8_puma_pd_gravity),
    # ---- end 003 --------------------------------------------------------------------------
    # ---- document 002 (Stewart platform) --------------------------------------------------
    SchemeEntry("spbm_fig5_adaptive", "002", "Fig. 5",
                "Joint-space adaptive control of the SPBM: Cartesian trajectory planner → "
                "inverse kinematics → adaptive PD (eqs. 40, 76-77) → SPBM (SAP plant, closed "
                "chains) ← payload; LDTs → PD and forward kinematics",
                lambda: stewart.spbm_joint_space_loop("adaptive", "vertical",
                                                         log_period=None)),
    SchemeEntry("spbm_fig5_fixed", "002", "Fig. 5 (fixed gains)",
                "The same scheme with the fixed-gain leg PD (the paper's comparison controller)",
                lambda: stewart.spbm_joint_space_loop("fixed", "vertical", log_period=None)),
    # ---- end 002 --------------------------------------------------------------------------
)

SCHEMES: Registry[SchemeEntry] = Registry("block scheme", key=lambda e: e.name,
                                          unknown_error=UnknownSchemeError)
for _entry in CATALOG:
    SCHEMES.add(_entry)
