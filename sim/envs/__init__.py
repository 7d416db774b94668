"""The Gymnasium environments: ``quadtrack/Track-v0`` (``track``), and its native vector form (``vector``).

Importing ``quadtrack.envs.track`` registers the id with Gymnasium.
"""
