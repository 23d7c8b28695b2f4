"""Scenarios: whole runs in the simulator that wire a controller, a simulated operator and a
robot together (pointing to explore, seed 003 in docs/seeds.md, in
:mod:`wigwag.scenarios.explore`).

They sit above ``control``, ``features`` and ``robots`` and import from all three, which is
why they are not part of any of them.
"""
