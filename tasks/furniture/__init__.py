"""Furniture built with mujoco.MjSpec: counter with drawers, fridge, tables, TV stand, sofa, chair."""
