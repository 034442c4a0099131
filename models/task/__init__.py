"""The task POMDP (level `task`): structure (targets, articulations, names), tables (B, A, C) and
level (declare_task, outcome events, the announcement of each choice to the levels below)."""
