"""HAIF: the continuous hierarchical active inference whole-body controller, declared on fg_engine.

arm (any serial hinge chain from models.kinematics.KinematicChain), differential-drive base,
whole-body coupling, goals (attractors) and repulsors (joint limits, obstacles), and the
controller object that runs one control tick through the fg_engine scheduler.
"""
