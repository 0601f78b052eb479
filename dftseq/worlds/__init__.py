"""Worlds the agent acts in.

``abstract``: the transition simulator; ``bullet``: the pybullet youBot (imported on demand).
"""
