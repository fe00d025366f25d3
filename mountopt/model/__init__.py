"""The physical model: body, mounts, the one M/K assembly and the one eigen kernel.

Everything here works for numpy numbers (with batch dimensions) and, where it builds
matrices, for CasADi symbols: the analysis and the optimiser share one model.
"""

from mountopt.model.assembly import (
    angles_from_rotation,
    mass_matrix,
    mount_deflections,
    mount_stiffness_matrices,
    rotation_matrix,
    stiffness_matrix,
)
from mountopt.model.design import DEFAULT_SCALES, DEFAULT_VARY, GROUPS, DesignSpace, Parameter
from mountopt.model.eigen import Modes, assign_modes, energy_fractions, hz, whiten, whitening
from mountopt.model.forcing import DynamicRates, Excitation, OperatingRange
from mountopt.model.restraint import check_conditioning, check_restrained
from mountopt.model.system import (
    DOF_LABELS,
    DOF_NAMES,
    LIMIT_KEYS,
    MOUNT_AXES,
    Body,
    LoadCase,
    Mount,
    MountSystem,
)
from mountopt.model.validate import check_band

__all__ = [
    "DEFAULT_SCALES",
    "DEFAULT_VARY",
    "DOF_LABELS",
    "DOF_NAMES",
    "GROUPS",
    "LIMIT_KEYS",
    "MOUNT_AXES",
    "Body",
    "DesignSpace",
    "DynamicRates",
    "Excitation",
    "LoadCase",
    "Modes",
    "Mount",
    "MountSystem",
    "OperatingRange",
    "Parameter",
    "angles_from_rotation",
    "assign_modes",
    "check_band",
    "check_conditioning",
    "check_restrained",
    "energy_fractions",
    "hz",
    "mass_matrix",
    "mount_deflections",
    "mount_stiffness_matrices",
    "rotation_matrix",
    "stiffness_matrix",
    "whiten",
    "whitening",
]
