"""HAIF: the continuous hierarchical active inference controller, declared into a graph.

`declare_whole_body` (models.haif.whole_body) and `declare_arm` (models.haif.fixed_arm) add a
controller level, its ports, goal-set target, action variables and events to a graph that
someone else ticks (the agent); `standalone` wraps either in a graph and scheduler of its own.
Parts: the arm (any serial hinge chain), the differential-drive base, goals (attractors from a
models.goals.GoalSet, `goal_target`; linked from above by `links.GoalSetLink`), repulsors (joint
limits; obstacles through the port `<prefix>.obstacles`), events (`events`) and the lowerings of
its factor kinds into the fused Gauss-Newton plan of the level's update (`lowerings`, `schedule`).
"""
