"""Worlds the agent acts in: ``abstract`` (transition simulator) and ``bullet`` (pybullet youBot, imported only on demand)."""
