# GENERATED from solutions/__init__.py by `kickoff exercises`: do not edit.
"""The reference team: every algorithm of the paper, readable, and a team that plays a match.

A team package: ``team.toml`` names the role classes (``roles.py``) and tasks. The algorithms
(path planner, reflective kick, value of safety and of danger) live in their own modules.
"""
