# Given: this file works as it is; read it, use it, change it if you need to.
"""The reference team: every algorithm of the paper, readable, and a team that plays a match.

A team package: ``team.toml`` names the role classes (``roles.py``) and tasks. The algorithms
(path planner, reflective kick, value of safety and of danger) live in their own modules.
"""
