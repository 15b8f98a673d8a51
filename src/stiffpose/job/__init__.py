"""The drilling job (docs/method.md §10): posture candidates per hole, the choice of one per hole and
the hole order together (ladder graph + travelling salesman), time-optimal joint moves, collision
along every motion, and deflection compensation.  Work in progress: see the open issue "The
drilling job"; the pieces here are tested on their own."""
