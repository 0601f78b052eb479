"""The abstract world the agent acts in.

``abstract``: the transition simulator. The pybullet youBot is its own layer, :mod:`dftseq.bullet`.
"""
