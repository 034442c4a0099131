"""Procedural ReplicaCAD-like apartments: 5 floor plans (macro layouts) x 21 furniture variations."""
