"""HAIF: the continuous hierarchical active inference whole-body controller, declared on fg_engine.

arm (any serial hinge chain from models.kinematics.KinematicChain), differential-drive base,
whole-body coupling, goals (attractors) and repulsors (joint limits, obstacles), and the
controller object that runs one control tick through the fg_engine scheduler. A controller's
level can sit inside a larger graph (`graph=`, `parent=`): `links.link_ee_goal` averages its
end-effector goal over a discrete control above it, and `events` reports "goal reached" and
"grasp failed" (from the holding flag on port `arm.is_holding`) upward.
"""
