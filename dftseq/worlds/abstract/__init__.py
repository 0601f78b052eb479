"""The abstract transition world: failure model, preconditions, durations, hidden progress."""
