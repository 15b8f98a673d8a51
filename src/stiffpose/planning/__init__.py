"""Planners: drilling posture and worktable placement."""
