"""The drilling job (docs/method.md §10, docs/job.md): posture candidates per hole, the choice of one
per hole and the hole order together (ladder graph + travelling salesman), time-optimal joint moves,
collision along every motion with via-points where a move is blocked (retract heights, OMPL's
RRT-Connect), and deflection compensation; :func:`stiffpose.job.plan.plan_job` is the engine."""
