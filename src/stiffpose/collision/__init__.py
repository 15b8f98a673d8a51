"""Collision checking with FCL on trimesh meshes: the robot's bodies, the tool and the cell."""

from stiffpose.collision.scene import ClearanceReport, CollisionScene

__all__ = ["ClearanceReport", "CollisionScene"]
