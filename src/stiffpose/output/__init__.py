"""Figures (matplotlib): workspace, capability map, zones, postures, floor maps."""
