"""stiffpose — posture planning against an identified joint-stiffness model.

>>> import stiffpose as sp
>>> robot = sp.load_robot("fanuc_m10ia")
>>> robot.fk([0, 0, 0, 0, 0, 0]).shape
(4, 4)
"""

from .errors import InfeasibleError, InputError, SolverError, StiffposeError
from .frames import abg_to_matrix, matrix_to_abg, tool_direction
from .kinematics import BRANCH_NAMES, IKSolutions
from .robot import Robot, load_robot
from .stiffness import Equilibrium, complementary_stiffness, compliance, deflection, equilibrium
from . import identification
from .identification import (Measurements, design_experiment, identify, read_measurements,
                             simulate_measurements, thesis_grid, thesis_postures, write_measurements)
from .dexterity import ZoneResult, dexterous_zone, thesis_zone
from .workspace import CapabilityMap, WorkspaceCloud, capability_map, workspace_cloud
from .scenario import Scenario, load_scenario
from .planning.posture import Hole, PostureResult, plan_posture, plan_postures
from .planning import holes as _holes  # noqa: F401  (sp.planning.holes.read_holes)
from .planning.holes import read_holes
from .planning.placement import PlacementProblem, PlacementResult, load_problem, place_worktable
from .singularity import SingularityLimits, SingularityMargins, singularity_margins

__version__ = "0.1.0"

__all__ = [
    "BRANCH_NAMES", "Equilibrium", "IKSolutions", "complementary_stiffness", "compliance", "deflection",
    "equilibrium", "InfeasibleError", "InputError", "Robot", "SingularityLimits",
    "SingularityMargins", "SolverError", "StiffposeError", "abg_to_matrix", "load_robot",
    "matrix_to_abg", "singularity_margins", "tool_direction", "identification", "Measurements",
    "design_experiment", "identify", "read_measurements", "simulate_measurements", "thesis_grid",
    "thesis_postures", "write_measurements", "ZoneResult", "dexterous_zone", "thesis_zone",
    "CapabilityMap", "WorkspaceCloud", "capability_map", "workspace_cloud",
    "Scenario", "load_scenario", "Hole", "PostureResult", "plan_posture", "plan_postures", "read_holes",
    "PlacementProblem", "PlacementResult", "load_problem", "place_worktable",
]
