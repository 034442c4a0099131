"""Skills: goal sequences for the whole-body controller and the `skill` level that steps them.

steps (Step, Skill, Signal), manipulation (pick, place, move), articulation (open / close drawers
and the fridge door), posture (arm configurations, hand orientations), level (declare_skills,
link_command, link_approach), model_binding (declaring into a Model or a bare Graph; used by every
discrete level of the agent, so this package imports nothing eagerly).
The seed paper's PickFromDrawer is open_drawer + pick + close_drawer at the task level, and
PickFromFridge open_door + pick + close_door.
"""
