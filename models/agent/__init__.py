"""The agent: every level of the hierarchy in one graph, one scheduler tick per control step."""
