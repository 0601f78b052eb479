"""learn: T(λ) / SARSA(λ) / Q(λ) update rules, per-trial RNG, batched kernel, metrics.

See docs/learning.md.
"""

import os

# OpenMP threads spin after each parallel region by default; on a shared, loaded machine
# that made every short ``TrialBatch.advance`` call cost ~20 ms instead of ~0.1 ms.
# Only a default: an explicit OMP_WAIT_POLICY wins; no effect once OpenMP is initialised.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
