"""dftseq: learning behaviour sequences with neural dynamics.

Elementary behaviours (EBs) from Dynamic Field Theory -- intention, condition of
satisfaction (CoS), condition of dissatisfaction (CoD) -- chained by adaptive weights
that T(lambda) or SARSA(lambda) learn from (shaped) reward.
"""

__version__ = "0.1.0"
