"""Drilling posture planning and worktable placement."""
