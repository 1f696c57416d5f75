"""The simulator: physics, robot models, vision, radio, the automatic referee, lockstep.

Import the modules themselves (``sim.simulator``, ``sim.control``, ...); the package exports
nothing, so that ``python -m sim.X`` runs module X once.
"""
