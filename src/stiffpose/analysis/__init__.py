"""Analyses of a robot: singularity measures, the VJM stiffness model, deflection objectives, the
dexterous zone, workspace clouds and the capability map."""
