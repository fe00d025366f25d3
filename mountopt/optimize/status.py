"""The small set of solver statuses mountopt reports, mapped from IPOPT's return status.

========================  ===========================================================
status                    meaning
========================  ===========================================================
``optimal``               IPOPT converged to its tolerances, and the check with scipy's
                          ``eigh`` of the final design agrees
``optimal_inaccurate``    IPOPT stopped at its "acceptable" level (looser tolerances);
                          the check agrees. A warning is issued.
``infeasible``            no design satisfying the constraints was found (from any start)
``iteration_limit``       IPOPT hit its iteration or time limit
``check_failed``          IPOPT claimed convergence, but the independent ``eigh`` check
                          of the final design disagrees with the NLP's eigenvalues or
                          finds the constraints violated
``gap_not_reached``       a catalogue search stopped (at its node limit) before its best
                          set was within the asked gap of its lower bound: the best
                          feasible set found (checked) and the gap it reached are
                          reported, not proven within the gap asked; or before it found
                          any feasible set (no proof that none exists)
``failed``                any other stop (restoration failure, invalid numbers, ...)
========================  ===========================================================

Only ``optimal`` and ``optimal_inaccurate`` count as ``success``.
"""

from __future__ import annotations

__all__ = ["FAILED", "STATUSES", "SUCCESS_STATUSES", "from_ipopt"]

OPTIMAL = "optimal"
OPTIMAL_INACCURATE = "optimal_inaccurate"
INFEASIBLE = "infeasible"
ITERATION_LIMIT = "iteration_limit"
CHECK_FAILED = "check_failed"
GAP_NOT_REACHED = "gap_not_reached"
FAILED = "failed"

STATUSES = (
    OPTIMAL,
    OPTIMAL_INACCURATE,
    INFEASIBLE,
    ITERATION_LIMIT,
    CHECK_FAILED,
    GAP_NOT_REACHED,
    FAILED,
)
SUCCESS_STATUSES = frozenset({OPTIMAL, OPTIMAL_INACCURATE})

_IPOPT = {
    "Solve_Succeeded": OPTIMAL,
    "Solved_To_Acceptable_Level": OPTIMAL_INACCURATE,
    "Feasible_Point_Found": OPTIMAL_INACCURATE,
    "Infeasible_Problem_Detected": INFEASIBLE,
    "Maximum_Iterations_Exceeded": ITERATION_LIMIT,
    "Maximum_CpuTime_Exceeded": ITERATION_LIMIT,
    "Maximum_WallTime_Exceeded": ITERATION_LIMIT,
}


def from_ipopt(return_status: str) -> str:
    """Map IPOPT's ``return_status`` string to one of :data:`STATUSES`.

    Examples
    --------
    >>> from_ipopt("Solve_Succeeded"), from_ipopt("Restoration_Failed")
    ('optimal', 'failed')
    """
    return _IPOPT.get(return_status, FAILED)
